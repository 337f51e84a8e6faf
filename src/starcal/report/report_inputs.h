#pragma once
// What the report reads from an output folder of `starcal calibrate` / `starcal run`:
// calibration.json, frames.csv, stars.csv (required), accuracy.json (optional) and any CSV/JSON
// files under analysis/ (optional, drawn generically).
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/camera/camera_model.h"
#include "starcal/core/csv.h"

namespace starcal::report {

// One row of frames.csv. Missing numbers are NaN.
struct FrameRow {
  std::string frame_id, series, time_utc, status, reason;
  double exposure_ms = NAN;
  int stars_identified = 0, stars_used = 0;
  double residual_rms_um = NAN;                       // frame residual RMS (um)
  Eigen::Vector3d attitude_sigma_arcsec{NAN, NAN, NAN};  // 1-sigma about camera X, Y, Z
  std::map<std::string, double> temperatures_c;       // sensor name -> deg C
};

// One row of stars.csv. Residuals are NaN when the star has no calibration solution.
// (Ordered without padding: 112 bytes; a long series' report holds millions.)
struct StarRow {
  std::string frame_id;
  Eigen::Vector2d measured_px{NAN, NAN};
  Eigen::Vector2d residual_um{NAN, NAN};              // with distortion correction
  Eigen::Vector2d residual_uncorrected_um{NAN, NAN};  // without distortion correction
  long long catalog_id = 0;
  double mag = NAN, bv = NAN;
  int frame_index = -1;  // index in ReportInputs::frames, -1 when the frame is not listed
  char spectral_class = '?';
  bool used = false;
};

// An extra analysis file (DIR/analysis/*.csv or *.json).
struct AnalysisFile {
  std::string name;                 // file name without folder
  std::string path;
  std::optional<CsvTable> table;    // for CSV
  nlohmann::json json;              // for JSON
};

// Everything the report draws.
struct ReportInputs {
  std::string dir;
  nlohmann::json calibration;       // calibration.json
  camera::CameraModel camera;       // its camera model
  std::vector<FrameRow> frames;
  std::vector<StarRow> stars;
  nlohmann::json accuracy;          // accuracy.json, null when absent
  std::vector<AnalysisFile> analysis;  // sorted by name
  std::vector<std::string> notes;   // what could not be read (file: reason)
};

// Reads an output folder. Throws InputError naming the file for a missing or malformed
// required file (a count of frames.csv or a catalog_id of stars.csv that is not an integer
// from 0 to INT_MAX / 2^53 included); a malformed optional file becomes a note.
ReportInputs ReadReportInputs(const std::string& dir);

}  // namespace starcal::report
