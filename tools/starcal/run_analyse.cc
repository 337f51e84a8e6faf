// starcal analyse: identify, calibrate (joint, per-series x0, y0, f) and run the series analyses
// (docs/analyses.md); writes calibration.json (with the temperature model), frames.csv,
// stars.csv and analysis/*.csv|json into --out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <fmt/format.h>

#include "analysis_args.h"
#include "commands.h"
#include "common.h"
#include "identify_args.h"
#include "starcal/analysis/analyses.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/sim/simulator.h"

namespace starcal::cli {

namespace {

struct AnalyseArgs {
  std::string manifest, out, truth;
  int degree = 5;
  AnalysisArgs analysis;
  IdentifyArgs id;
};

int RunAnalyse(const AnalyseArgs& a) {
  const series::Manifest m = ReadManifestForCommand(a.manifest);
  const analysis::AnalysisOptions ao = MakeAnalysisOptions(a.analysis, a.degree);

  const catalog::Catalog cat = LoadCatalogFor(m, a.id.quiet);
  ProgressPrinter progress("identify", a.id.quiet);
  const auto reports = pipeline::IdentifyFrames(m, cat, MakeIdentifyOptions(a.id), std::ref(progress));
  if (!a.id.quiet) std::fprintf(stderr, "%s\n", IdentificationSummary(reports).c_str());
  std::vector<int> frame_of_report;
  const auto frames = pipeline::CalibrationFrames(reports, &frame_of_report);
  const camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  const double f0 = pipeline::MeanIdentifiedFocalLengthMm(reports, m.camera.focal_length_mm);
  calibrate::JointOptions jo;
  jo.distortion_degree = a.degree;
  jo.num_threads = 1;  // deterministic: see RunCalibration in run_calibrate.cc
  const calibrate::CalibrationResult result = calibrate::CalibrateJoint(frames, sensor, f0, jo);

  MakeDirectories(a.out);
  std::printf("joint calibration of %d frames, %d series; residual RMS %.4f um (without distortion %.4f um)\n",
              static_cast<int>(frames.size()), static_cast<int>(result.series.size()), result.fit.residual_rms_um,
              result.fit.residual_rms_uncorrected_um);
  const analysis::AnalysisOutcome outcome = RunSeriesAnalyses(m, frames, result, f0, ao, a.out, false);

  // Outputs of calibrate, with the temperature model.
  nlohmann::json opts = IdentifyArgsJson(a.id);
  opts["method"] = "joint";
  opts["distortion_degree"] = a.degree;
  AddAnalysisArgsJson(a.analysis, &opts);
  nlohmann::json cj = calibrate::CalibrationJson(result, frames, Provenance(CommandLine(), opts, &m));
  if (outcome.temperature_model) cj["temperature_model"] = analysis::TemperatureModelJson(*outcome.temperature_model);
  if (outcome.colour_model) cj["colour_model"] = *outcome.colour_model;
  WriteFileAtomic(a.out + "/calibration.json", cj.dump(2) + "\n");
  WriteFrameTables(a.out, WithCalibrationOutcome(reports, result, frame_of_report), &result, frame_of_report);

  if (!a.truth.empty() && outcome.temperature_model) {
    const sim::Truth truth = sim::ReadTruth(a.truth);
    const auto& tm = *outcome.temperature_model;
    std::vector<double> temps;
    const int steps = 10;
    for (int k = 0; k <= steps; ++k) temps.push_back(tm.min_c + (tm.max_c - tm.min_c) * k / steps);
    const auto checks = analysis::CheckTemperatureModel(result.camera, cj["temperature_model"], truth.camera,
                                                        truth.focal_slope_um_per_c, truth.temperature_reference_c, temps);
    nlohmann::json tc = nlohmann::json::array();
    double worst = 0;
    for (const auto& c : checks) {
      tc.push_back({{"temperature_c", c.temperature_c}, {"mapping_error_rms_um", c.rms_um}, {"mapping_error_max_um", c.max_um}});
      worst = std::max(worst, c.rms_um);
    }
    nlohmann::json tj = {{"truth", a.truth}, {"true_focal_slope_um_per_c", truth.focal_slope_um_per_c},
                         {"temperature_model_mapping_error", tc}, {"worst_mapping_error_rms_um", worst}};
    WriteFileAtomic(a.out + "/analysis/truth_check.json", tj.dump(2) + "\n");
    std::printf("  vs truth: slope %.4f um/C true; mapping error with the temperature model <= %.4f um RMS over %.1f..%.1f C\n",
                truth.focal_slope_um_per_c, worst, tm.min_c, tm.max_c);
  }
  return 0;
}

}  // namespace

Command AddAnalyse(CLI::App& app) {
  auto* sub = app.add_subcommand("analyse", "Identify, calibrate and run the series analyses: analysis/*.csv|json");
  auto a = std::make_shared<AnalyseArgs>();
  sub->add_option("manifest", a->manifest, "Series manifest (JSON)")->required();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--distortion-degree", a->degree, "Degree of the distortion polynomials")->check(CLI::Range(1, 8))->capture_default_str();
  AddAnalysisArgs(sub, &a->analysis);
  sub->add_option("--truth", a->truth, "truth.json of a simulation: checks the temperature model")->check(CheckTruthFile);
  AddIdentifyArgs(sub, &a->id);
  return {sub, [a]() { return RunAnalyse(*a); }};
}

}  // namespace starcal::cli
