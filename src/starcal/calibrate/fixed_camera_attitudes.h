#pragma once
// Attitudes of frames with a fixed calibration: the test half of a hold-out (pipeline/holdout.h,
// model_selection.h) and `starcal attitude`.
#include <vector>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/camera/camera_model.h"

namespace starcal::calibrate {

// Fits the attitude of every frame with `camera` held fixed (principal point, f, distortion).
// Starts from each frame's cam_from_icrs. Each star is weighted by 1 / hypot(its centroid sigma,
// sigma_floor_px): the floor stands for errors the detector's sigma does not know (seeing,
// catalogue positions), so bright stars with tiny formal sigmas do not pull the whole fit.
// outlier_sigma > 0 drops stars whose residual exceeds
// outlier_sigma robust sigmas (1.4826 MAD of the per-axis residuals, iterated); 0 keeps all.
// Returns result.camera = camera, result.frames (attitude, 1-sigma, per-axis RMS in um over
// the kept stars), result.stars (every star, `used` = kept) and fit.residual_rms_um / observations
// / rejected over all frames. Frames whose fit fails are marked used = false with a reason.
CalibrationResult SolveAttitudesWithFixedCamera(
    const std::vector<CalibrationFrame>& frames, const camera::CameraModel& camera,
    double outlier_sigma = 0.0, double sigma_floor_px = 0.0);

}  // namespace starcal::calibrate
