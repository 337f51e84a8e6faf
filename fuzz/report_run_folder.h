#pragma once
// A small valid output folder of `starcal calibrate` / `run`, as `starcal report` reads it
// (report/report_inputs.h), written through starcal's own writers: calibration.json by
// calibrate::CalibrationJson, frames.csv by calibrate::FramesCsv, stars.csv by
// calibrate::WriteStarsCsv, accuracy.json by pipeline::AccuracyJson, analysis CSVs by CsvWriter
// with the columns the report draws. Shared by the seed writer (make_library_seeds.cc: each file
// is one seed of fuzz_report) and fuzz_report (the files of its scratch folder that the input
// does not replace).
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_cameras.h"
#include "fuzz_support.h"
#include "starcal/calibrate/calibration_io.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/pipeline/truth_check.h"

namespace starcal::fuzz {

// (path relative to the folder, content) of every file, calibration.json first.
inline std::vector<std::pair<std::string, std::string>> ReportRunFolder() {
  calibrate::CalibrationResult result;
  result.method = "joint";
  result.camera = PolynomialCamera();
  result.parameter_names = {"u0_mm", "v0_mm", "f_mm"};
  result.covariance = 1e-8 * Eigen::Matrix3d::Identity();
  result.fit.observations = 9;
  result.fit.residual_rms_um = 0.4;
  std::vector<calibrate::FrameReport> reports;
  for (int f = 0; f < 3; ++f) {
    calibrate::FrameReport r;
    r.frame_id = "f00" + std::to_string(f);
    r.series = f < 2 ? "s01" : "s02";
    r.time_utc = "2016-07-02T21:0" + std::to_string(f) + ":00.000Z";
    r.exposure_ms = 500.0 * (1 + f % 2);
    r.temperatures_c = {{"T4", 18.0 + 2 * f}};
    r.stars_detected = 4;
    r.identified_by = "lost_in_space";
    r.identification.ok = true;
    r.identification.cam_from_icrs = Eigen::Quaterniond(0.9, 0.1 * f, -0.2, 0.3).normalized();
    r.identification.focal_length_mm = 25.0;
    calibrate::FrameSolution s;
    s.used = f != 2;
    s.cam_from_icrs = r.identification.cam_from_icrs;
    s.attitude_sigma_rad = {2e-6, 3e-6, 4e-5};
    s.residual_rms_um = 0.3 + 0.1 * f;
    s.stars_used = 3;
    r.solution = s;
    for (int k = 0; k < 3; ++k) {
      identify::StarObservation o;
      o.detection_index = k;
      o.measured_px = {40.0 + 250 * k + 10 * f, 30.0 + 180 * k};
      o.catalog_id = 1000 + 10 * f + k;
      o.v_mag = 3.0f + k;
      o.b_v = 0.2f * k;
      o.spectral_class = "AGM"[k];
      o.flux = 1500.0 / (k + 1);
      o.predicted_px = o.measured_px + Eigen::Vector2d(0.02, -0.01);
      r.identification.stars.push_back(o);
      calibrate::StarSolution star;
      star.frame = f;
      star.star = k;
      star.used = k != 1 || f != 0;
      star.predicted_px = o.predicted_px;
      star.residual_um = {0.1 * (k - 1), -0.05 * f};
      star.residual_uncorrected_um = {2.0 * k - 1.5, 1.2 - f};
      result.stars.push_back(star);
    }
    result.frames.push_back(s);
    reports.push_back(r);
  }
  const nlohmann::json provenance = {{"starcal_version", "0.0-fuzz"}, {"command", "calibrate"}};
  CsvWriter accuracy_frames({"frame_id", "error_x_arcsec", "error_y_arcsec", "error_z_arcsec",
                             "error_uncorrected_x_arcsec", "error_uncorrected_y_arcsec", "error_uncorrected_z_arcsec"});
  CsvWriter temperature_frames({"frame_id", "series", "f_mm", "f_sigma_um", "x0_px", "y0_px", "x0_sigma_um", "y0_sigma_um"});
  for (int f = 0; f < 3; ++f) {
    accuracy_frames.Add(reports[f].frame_id).Add(0.5 * f).Add(-0.3).Add(4.0 + f).Add(1.5).Add(-2.0).Add(9.0).EndRow();
    temperature_frames.Add(reports[f].frame_id).Add(reports[f].series).Add(25.0 + 1e-3 * f).Add(0.8);
    temperature_frames.Add(321.5 + 0.1 * f).Add(238.0).Add(0.4).Add(0.5).EndRow();
  }
  pipeline::RunTruthComparison truth;
  for (const char* series : {"s01", "s02"}) {
    pipeline::SeriesTruthComparison s{series, {}};
    s.comparison.mapping_rms_um = 0.08;
    s.comparison.mapping_max_um = 0.3;
    s.comparison.attitude_error_rms_arcsec = {0.4, 0.5, 6.0};
    s.comparison.attitude_sigma_rms_arcsec = {0.35, 0.45, 5.0};
    s.comparison.x0_error_um = 0.2;
    s.comparison.f_error_um = -0.6;
    s.comparison.frames = series[2] == '1' ? 2 : 1;
    truth.series.push_back(s);
  }
  truth.pooled = truth.series[0].comparison;
  truth.pooled.frames = 3;
  // stars.csv goes to its file by its writer (streamed); read back through a scratch file.
  const std::string stars_path = ScratchPath(".seed_stars.csv");
  calibrate::WriteStarsCsv(stars_path, reports, &result, {0, 1, 2});
  const std::string stars_csv = ReadFile(stars_path);
  std::remove(stars_path.c_str());
  return {{"calibration.json", calibrate::CalibrationJson(result, {}, provenance).dump(1) + "\n"},
          {"frames.csv", calibrate::FramesCsv(reports)},
          {"stars.csv", stars_csv},
          {"accuracy.json", pipeline::AccuracyJson(truth, result).dump(1) + "\n"},
          {"analysis/accuracy_frames.csv", accuracy_frames.text()},
          {"analysis/temperature_frames.csv", temperature_frames.text()},
          {"analysis/notes.json", nlohmann::json{{"note", "made-up analysis"}, {"values", {1, 2.5, nullptr}}}.dump() + "\n"}};
}

}  // namespace starcal::fuzz
