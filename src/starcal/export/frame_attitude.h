#pragma once
// The attitude of one frame as `starcal export --format fits-sip` reads it from a frames.csv of
// `starcal calibrate` / `run` (calibrate/calibration_io.h writes it): the row of the chosen
// frame_id, its cam_from_icrs quaternion (qw, qx, qy, qz) and time_utc.
#include <Eigen/Geometry>
#include <string>

namespace starcal::exports {

// One frame's row of frames.csv.
struct FrameAttitude {
  std::string frame_id;             // as in the file
  std::string time_utc;             // empty when the file has no time_utc column
  Eigen::Quaterniond cam_from_icrs;  // unit quaternion
};

// Reads frames.csv at `frames_csv` and returns the row whose frame_id is `frame_id` (the last
// such row), or its only row when `frame_id` is empty. Throws InputError naming the file (and
// line) for a file that does not parse, a missing column, no such frame, several frames and no
// frame_id, a quaternion that is not a unit quaternion (to 1e-6), or a frame_id or time_utc
// that the FITS header's FRAMEID / DATE-OBS card cannot hold (exports::FitsStringValueFits).
FrameAttitude ReadFrameAttitude(const std::string& frames_csv, const std::string& frame_id);

}  // namespace starcal::exports
