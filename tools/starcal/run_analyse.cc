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
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/pipeline/run.h"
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
  pipeline::RunOptions options;
  options.identify = MakeIdentifyOptions(a.id);
  options.calibration.distortion_degree = a.degree;
  options.analyses = true;
  options.analysis = MakeAnalysisOptions(a.analysis, a.degree);
  options.analysis_dir = a.out;
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError(why);
  const series::Manifest m = ReadManifestForCommand(a.manifest);
  const std::optional<sim::Truth> truth = a.truth.empty() ? std::nullopt : std::optional(sim::ReadTruth(a.truth));
  const catalog::Catalog cat = LoadCatalogFor(m, a.id.quiet);
  ProgressPrinter progress("identify", a.id.quiet);
  pipeline::RunHooks hooks;
  hooks.identify_progress = std::ref(progress);
  hooks.on_identified = [&](const std::vector<calibrate::FrameReport>& reports) {
    if (!a.id.quiet) std::fprintf(stderr, "%s\n", IdentificationSummary(reports).c_str());
  };
  MakeDirectories(a.out);
  const pipeline::RunResult run = pipeline::Run(options, m, cat, hooks);
  const calibrate::CalibrationResult& result = run.calibration;
  std::printf("joint calibration of %d frames, %d series; residual RMS %.4f um (without distortion %.4f um)\n",
              static_cast<int>(run.frames.size()), static_cast<int>(result.series.size()), result.fit.residual_rms_um,
              result.fit.residual_rms_uncorrected_um);
  const analysis::AnalysisOutcome& outcome = *run.analyses;
  PrintAnalysesSummary(outcome, a.out);

  // Outputs of calibrate, with the temperature model.
  nlohmann::json opts = IdentifyArgsJson(a.id);
  opts["method"] = "joint";
  opts["distortion_degree"] = a.degree;
  AddAnalysisArgsJson(a.analysis, &opts);
  const nlohmann::json cj = run.CalibrationJson(Provenance(CommandLine(), opts, &m));
  WriteFileAtomic(a.out + "/calibration.json", cj.dump(2) + "\n");
  WriteFrameTables(a.out, run.reports, &result, run.frame_of_report, &run.frames);

  if (truth && outcome.temperature_model) {
    const auto& tm = *outcome.temperature_model;
    std::vector<double> temps;
    const int steps = 10;
    for (int k = 0; k <= steps; ++k) temps.push_back(tm.min_c + (tm.max_c - tm.min_c) * k / steps);
    const auto checks = analysis::CheckTemperatureModel(result.camera, cj["temperature_model"], truth->camera,
                                                        truth->focal_slope_um_per_c, truth->temperature_reference_c, temps);
    nlohmann::json tc = nlohmann::json::array();
    double worst = 0;
    for (const auto& c : checks) {
      tc.push_back({{"temperature_c", c.temperature_c}, {"mapping_error_rms_um", c.rms_um}, {"mapping_error_max_um", c.max_um}});
      worst = std::max(worst, c.rms_um);
    }
    nlohmann::json tj = {{"truth", a.truth}, {"true_focal_slope_um_per_c", truth->focal_slope_um_per_c},
                         {"temperature_model_mapping_error", tc}, {"worst_mapping_error_rms_um", worst}};
    WriteFileAtomic(a.out + "/analysis/truth_check.json", tj.dump(2) + "\n");
    std::printf("  vs truth: slope %.4f um/C true; mapping error with the temperature model <= %.4f um RMS over %.1f..%.1f C\n",
                truth->focal_slope_um_per_c, worst, tm.min_c, tm.max_c);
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
