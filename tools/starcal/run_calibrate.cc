// starcal calibrate / run / attitude: identify, calibrate (stepwise or joint), write outputs.
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <fmt/format.h>

#include "analysis_args.h"
#include "commands.h"
#include "common.h"
#include "step_progress.h"
#include "identify_args.h"
#include "starcal/analysis/field_fill.h"
#include "starcal/calibrate/ground_models.h"
#include "starcal/calibration/calibration.h"
#include "starcal/core/memory_info.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/holdout.h"
#include "starcal/pipeline/memory_estimate.h"
#include "starcal/pipeline/run.h"
#include "starcal/pipeline/truth_check.h"
#include "starcal/report/report.h"
#include "starcal/sim/simulator.h"

namespace starcal::cli {

namespace {

struct CalibrateArgs {
  std::string manifest, out, method = "joint", truth;
  std::string loss;              // empty: the method's default (joint: huber)
  int degree = -1;               // < 0: joint: chosen by the data; stepwise: 5
  int stepwise_iterations = -1;  // < 0: the method's default (stepwise: 3)
  double outlier_sigma = 5.0;
  bool per_series = true;
  bool holdout = false;
  std::string refraction = "none";  // none | estimate (ground frames without a site)
  std::vector<double> refraction_zenith_deg;  // RA, Dec (deg) where the zenith search starts; empty = blind
  double sigma_floor_px = 0.0;      // joint fit: per-star sigma floor (px)
  int pixel_phase = 0;              // joint fit: pixel-phase harmonics per axis (0 = off)
  bool no_analyses = false;  // run: skip the series analyses
  AnalysisArgs analysis;     // run: options of the series analyses
  IdentifyArgs id;
  CLI::App* app = nullptr;   // to tell the options given from the defaults
};

constexpr int kStepwiseDefaultDegree = 5;  // the paper's degree

void AddCalibrateArgs(CLI::App* sub, CalibrateArgs* a) {
  a->app = sub;
  sub->add_option("manifest", a->manifest, "Series manifest (JSON)")->required();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--method", a->method, "joint (all frames at once, Ceres) or stepwise (the paper's steps)")
      ->check(CLI::IsMember({"joint", "stepwise"}))->capture_default_str();
  sub->add_option("--distortion-degree", a->degree,
                  "Degree of the distortion polynomials (0 = pinhole; default: joint: chosen by cross-validation "
                  "over frames, with the ground models when none of --refraction, --sigma-floor-px, --pixel-phase "
                  "is given; stepwise: 5)")
      ->check(CLI::Range(0, 8));
  sub->add_option("--loss", a->loss, "Robust loss of the joint fit: huber (default), cauchy, none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  sub->add_option("--outlier-sigma", a->outlier_sigma, "Reject stars beyond this many robust sigmas")
      ->check(CLI::Range(2.0, 100.0))->capture_default_str();
  sub->add_option("--stepwise-iterations", a->stepwise_iterations, "Stepwise: repetitions of steps 3-4 (default 3)")
      ->check(CLI::Range(0, 50));
  sub->add_flag("--holdout", a->holdout,
                "Also cross-validate: per frame, calibrate on the others and fit it with that calibration "
                "fixed (holdout.csv, holdout.json, holdout_stars.csv)");
  sub->add_option("--refraction", a->refraction,
                  "estimate: fit one zenith and refraction constant shared by all frames (ground frames "
                  "whose manifest has no site; joint method)")
      ->check(CLI::IsMember({"none", "estimate"}))->capture_default_str();
  sub->add_option("--refraction-zenith-deg", a->refraction_zenith_deg,
                  "RA Dec (deg, ICRS) of the zenith at the frames' site and epoch, where the estimate starts "
                  "(default: found blind, searching the whole sky)")
      ->expected(2);
  sub->add_option("--sigma-floor-px", a->sigma_floor_px,
                  "Joint fit: added in quadrature to each star's centroid sigma (px)")
      ->check(CLI::Range(0.0, 10.0))->capture_default_str();
  sub->add_option("--pixel-phase", a->pixel_phase,
                  "Joint fit: estimate the centroids' pixel-phase (S-curve) bias with this many harmonics per axis")
      ->check(CLI::Range(0, 8))->capture_default_str();
  sub->add_option("--truth", a->truth, "truth.json of a simulation: writes accuracy.json")->check(CheckTruthFile);
  AddIdentifyArgs(sub, &a->id);
}

nlohmann::json CalibrateArgsJson(const CalibrateArgs& a) {
  nlohmann::json j = IdentifyArgsJson(a.id);
  j["method"] = a.method;
  if (a.degree >= 0) j["distortion_degree"] = a.degree;
  else if (a.method == "stepwise") j["distortion_degree"] = kStepwiseDefaultDegree;
  else j["distortion_degree"] = "chosen by the data";
  j["loss"] = a.loss.empty() ? "huber" : a.loss;
  j["outlier_sigma"] = a.outlier_sigma;
  j["stepwise_iterations"] = a.stepwise_iterations < 0 ? 3 : a.stepwise_iterations;
  j["refraction"] = a.refraction;
  if (!a.refraction_zenith_deg.empty()) j["refraction_zenith_deg"] = a.refraction_zenith_deg;
  j["sigma_floor_px"] = a.sigma_floor_px;
  j["pixel_phase"] = a.pixel_phase;
  return j;
}

// The summary of the leave-one-frame-out cross-validation (holdout.csv etc. hold the folds).
void PrintHoldout(const pipeline::HoldoutSummary& h) {
  std::printf("hold-out: %d/%d folds; held-out residual RMS %.4f px per axis; f spread %.3f px (mean %.4f mm), "
              "x0 spread %.3f px, y0 spread %.3f px\n",
              h.folds_ok, static_cast<int>(h.folds.size()), h.heldout_rms_px, h.f_spread_px, h.f_mean_mm,
              h.x0_spread_px, h.y0_spread_px);
  for (const auto& f : h.folds)
    if (!f.ok) std::fprintf(stderr, "hold-out fold %d (%s) failed: %s\n", f.fold, f.frame_id.c_str(), f.reason.c_str());
}

// The pipeline's options from the command line; checked before any work.
pipeline::RunOptions MakeRunOptions(const CalibrateArgs& a, bool full_run) {
  pipeline::RunOptions o;
  o.identify = MakeIdentifyOptions(a.id);
  pipeline::CalibrationOptions& c = o.calibration;
  c.method = a.method == "stepwise" ? pipeline::CalibrationMethod::kStepwise : pipeline::CalibrationMethod::kJoint;
  c.select_degree = a.degree < 0 && c.method == pipeline::CalibrationMethod::kJoint;
  c.selection_threads = a.id.threads;
  c.select_ground_models = c.select_degree && !a.app->count("--refraction") && !a.app->count("--sigma-floor-px") &&
                           !a.app->count("--pixel-phase");
  c.distortion_degree = a.degree >= 0 ? a.degree : kStepwiseDefaultDegree;
  pipeline::RobustLoss loss;
  if (pipeline::RobustLossFromName(a.loss, &loss)) c.loss = loss;  // (CLI11 admits only the names)
  c.outlier_sigma = a.outlier_sigma;
  if (a.stepwise_iterations >= 0) c.stepwise_iterations = a.stepwise_iterations;
  c.refraction = a.refraction == "estimate" ? pipeline::RefractionMode::kEstimate : pipeline::RefractionMode::kNone;
  if (!a.refraction_zenith_deg.empty()) {
    const double ra = a.refraction_zenith_deg[0] * kDegToRad, dec = a.refraction_zenith_deg[1] * kDegToRad;
    if (!std::isfinite(ra) || !(std::abs(dec) <= kPi / 2))
      throw OptionsError("--refraction-zenith-deg: Dec must lie in [-90, 90] deg");
    c.refraction_zenith_start_icrs = UnitVectorFromRaDec(ra, dec);
  }
  c.sigma_floor_px = a.sigma_floor_px;
  c.pixel_phase_harmonics = a.pixel_phase;
  o.holdout = a.holdout;
  o.analyses = full_run && !a.no_analyses && c.distortion_degree >= 1;
  if (o.analyses) {
    o.analysis = MakeAnalysisOptions(a.analysis, c.distortion_degree);
    o.analysis_dir = a.out;
  }
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError(why);
  return o;
}

int RunCalibration(const CalibrateArgs& a, bool full_run) {
  if (full_run) report::FindPlotlyJs("");  // report.html needs Plotly.js: checked before the work
  const pipeline::RunOptions options = MakeRunOptions(a, full_run);
  const series::Manifest m = ReadManifestForCommand(a.manifest);
  pipeline::CheckRunMemory(m, options.memory_budget_bytes);  // before the catalogue (Run checks it too)
#ifdef __GLIBC__
  // Image frames: their buffers (39 MB for a 20 MP frame) from the heap, and up to 128 MB of
  // freed memory kept there, so each frame reuses the last one's pages instead of mapping fresh
  // ones from the kernel, which zeroes them, and faulting them in again (sys time of `calibrate`
  // on a 12-frame 20 MP FITS series 0.40-0.47 s -> 0.28-0.37 s). Not for detection CSVs, where
  // the kept memory only adds to the peak (20,000 frames: 1.72 GB without, 1.89 GB with it), nor
  // before this point (reading a 100,000-frame manifest peaked at 282 MB instead of 134).
  if (std::any_of(m.frames.begin(), m.frames.end(), [](const series::FrameSpec& f) { return !f.image_path.empty(); })) {
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 128 << 20);
  }
#endif
  pipeline::MakeCalibrator(options.calibration, m, series::StartingFocalLengthMm(m.camera));  // refuses what the manifest rules out
  pipeline::CheckDetectionOptionsApply(m, options.identify);
  const std::optional<sim::Truth> truth = a.truth.empty() ? std::nullopt : std::optional(sim::ReadTruth(a.truth));
  const catalog::Catalog cat = LoadCatalogFor(m, a.id.quiet);
  ProgressPrinter progress("identify", a.id.quiet);
  // `run` resumes: per-frame identification results cached in <out>/.partial (pipeline/resume.h).
  std::optional<pipeline::ResumeCache> resume;
  if (full_run) {
    nlohmann::json key_options = CalibrateArgsJson(a);
    key_options.erase("threads");  // identification results do not depend on the thread count
    MakeDirectories(a.out);
    resume = pipeline::OpenResumeCache(a.out, a.manifest, key_options);
  }
  pipeline::RunHooks hooks;
  hooks.identify_progress = std::ref(progress);
  hooks.resume = resume ? &*resume : nullptr;
  hooks.resume_batch = std::max(8, 4 * a.id.threads);
  ProgressPrinter holdout_progress("hold-out", a.id.quiet);
  hooks.holdout_progress = std::ref(holdout_progress);
  hooks.begin_step = [&](const std::string& step) { return std::make_shared<StepProgress>(step, a.id.quiet); };
  hooks.on_identified = [&](const std::vector<calibrate::FrameReport>& reports) {
    if (!a.id.quiet) std::fprintf(stderr, "%s\n", IdentificationSummary(reports).c_str());
    for (const auto& r : reports)
      if (r.status != calibrate::FrameStatus::kOk) std::fprintf(stderr, "skipped frame %s: %s\n", r.frame_id.c_str(), r.reason.c_str());
    try {
      RequireIdentifiedFrame(reports, m.path);
    } catch (const NothingIdentifiedError&) {
      if (resume) pipeline::RemoveResumeCache(*resume);  // nothing left in --out (SPEC section 6)
      throw;
    }
  };
  if (full_run && !a.no_analyses && a.degree == 0)
    std::fprintf(stderr, "analyses skipped: they need --distortion-degree >= 1\n");
  pipeline::RunResult run = pipeline::Run(options, m, cat, hooks);
  for (const auto& w : run.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  for (const auto& note : run.notes) std::printf("%s\n", note.c_str());
  if (run.masks.hot_pixel_map || run.masks.given_mask_pixels > 0)
    std::printf("%s\n", pipeline::SeriesMasksLine(run.masks).c_str());
  const calibrate::CalibrationResult& result = run.calibration;
  const std::vector<calibrate::CalibrationFrame>& frames = run.frames;
  const std::vector<calibrate::FrameReport>& reports = run.reports;
  if (run.model_selection)
    for (const auto& line : calibrate::ModelSelectionLines(*run.model_selection)) std::printf("%s\n", line.c_str());
  MakeDirectories(a.out);
  if (run.analyses && !a.id.quiet) PrintAnalysesSummary(*run.analyses, a.out);
  nlohmann::json provenance_options = CalibrateArgsJson(a);
  if (run.analyses) AddAnalysisArgsJson(a.analysis, &provenance_options);
  if (run.model_selection) {  // the model used, as chosen
    const calibrate::JointOptions& chosen = run.model_selection->chosen;
    provenance_options["distortion_degree"] = chosen.distortion_degree;
    provenance_options["sigma_floor_px"] = chosen.sigma_floor_px;
    provenance_options["pixel_phase"] = chosen.pixel_phase_harmonics;
    provenance_options["refraction"] = chosen.refraction.estimate ? "estimate" : "none";
  }
  pipeline::WriteRunOutputs(run, a.out, Provenance(CommandLine(), provenance_options, &m), m.camera.pixel_pitch_um);
  const double pitch = m.camera.pixel_pitch_um;
  const camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  std::printf("%s calibration of %d frames (%d stars used, %d rejected) in %.2f s\n", result.method.c_str(),
              static_cast<int>(frames.size()), result.fit.observations, result.fit.rejected, result.fit.seconds);
  if (m.camera.parity != series::Parity::kNormal) std::printf("  %s\n", run.parity.Describe().c_str());
  // 1-sigma (um) of the top-level camera's x0, y0, f (the pooled camera of several series).
  const auto sigma_um = [&](int k) {
    return k < result.covariance.rows() ? std::sqrt(std::max(0.0, result.covariance(k, k))) * 1e3 : 0.0;
  };
  std::printf("  f  = %.6f mm +- %.3f um\n", result.camera.focal_length_mm, sigma_um(2));
  if (run.model_selection && run.model_selection->chosen.hold_principal_point)  // not fitted: no sigma to give
    std::printf("  x0 = %.3f px, y0 = %.3f px: held (not determined by these data)\n",
                result.camera.principal_point_px().x(), result.camera.principal_point_px().y());
  else
    std::printf("  x0 = %.3f px (%+.2f um) +- %.3f um, y0 = %.3f px (%+.2f um) +- %.3f um\n",
                result.camera.principal_point_px().x(), result.camera.principal_point_mm.x() * 1e3, sigma_um(0),
                result.camera.principal_point_px().y(), result.camera.principal_point_mm.y() * 1e3, sigma_um(1));
  std::printf("  residual RMS %.4f um (%.4f px), expected %.4f um; without distortion %.4f um\n",
              result.fit.residual_rms_um, result.fit.residual_rms_um / pitch, result.fit.expected_rms_um,
              result.fit.residual_rms_uncorrected_um);
  {
    // Attitude accuracy per axis (RMS of the per-frame 1-sigma) and the field fill K_f.
    Eigen::Vector3d sig2 = Eigen::Vector3d::Zero();
    int used = 0, rejected_frames = 0;
    for (const auto& f : result.frames) {
      if (!f.used) {
        ++rejected_frames;
        continue;
      }
      sig2 += f.attitude_sigma_rad.cwiseAbs2();
      ++used;
    }
    const analysis::FillGrid grid;
    analysis::CellCollector cells(sensor, grid);
    for (const auto& st : result.stars)
      if (st.used) cells.Add(frames[st.frame].stars[st.star].measured_px);
    const double kf = analysis::FieldFill(cells.Cells(), grid);
    const Eigen::Vector3d sig = used ? Eigen::Vector3d((sig2 / used).cwiseSqrt() * kRadToArcsec) : Eigen::Vector3d::Zero();
    std::printf("  attitude 1-sigma per frame (x, y, z) = (%.4f, %.4f, %.4f)\"; field fill K_f = %.3f (%dx%d cells)\n",
                sig.x(), sig.y(), sig.z(), kf, grid.cols, grid.rows);
    int skipped = 0;
    for (const auto& r : reports) skipped += r.status != calibrate::FrameStatus::kOk && r.status != calibrate::FrameStatus::kRejected ? 1 : 0;
    std::printf("  frames: %d used, %d rejected by the fit, %d not identified or unreadable (reasons in frames.csv)\n",
                used, rejected_frames, skipped);
  }
  if (truth) {
    const pipeline::RunTruthComparison comparison =
        pipeline::CompareRunWithTruth(result, frames, *truth, run.distortion_degree, a.truth);
    WriteFileAtomic(a.out + "/accuracy.json", pipeline::AccuracyJson(comparison, result).dump(2) + "\n");
    const calibrate::TruthComparison& cmp = comparison.pooled;
    std::printf("  vs truth: mapping error RMS %.4f um, max %.4f um; attitude error RMS (x, y, z) = "
                "(%.4f, %.4f, %.4f)\" vs predicted (%.4f, %.4f, %.4f)\"; x0 %+.3f um, y0 %+.3f um, f %+.3f um\n",
                cmp.mapping_rms_um, cmp.mapping_max_um, cmp.attitude_error_rms_arcsec.x(),
                cmp.attitude_error_rms_arcsec.y(), cmp.attitude_error_rms_arcsec.z(),
                cmp.attitude_sigma_rms_arcsec.x(), cmp.attitude_sigma_rms_arcsec.y(),
                cmp.attitude_sigma_rms_arcsec.z(), cmp.x0_error_um, cmp.y0_error_um, cmp.f_error_um);
  }
  if (run.holdout) PrintHoldout(*run.holdout);
  if (resume) pipeline::RemoveResumeCache(*resume);
  if (full_run) {  // the report
    // It reads the files just written: the series' stars in memory are released first (a long
    // series holds gigabytes of them; `result`, `frames` and `reports` are not used after this).
    run = pipeline::RunResult();
    ReturnFreedMemory();
    try {
      const report::ReportSummary s = [&] {
        StepProgress step("report", a.id.quiet);
        return report::WriteReport(a.out, report::ReportOptions{});
      }();
      std::printf("report: %s (%d figures, %.1f MB; %zu notes)\n", s.path.c_str(), s.figures, s.bytes / 1e6,
                  s.notes.size());
      for (const auto& note : s.notes) std::printf("  report note: %s\n", note.c_str());
    } catch (const Error& e) {  // `run` promises report.html: without it the command failed
      throw Error(std::string("report.html not written: ") + e.what());
    }
  }
  return 0;
}

}  // namespace

Command AddCalibrate(CLI::App& app) {
  auto* sub = app.add_subcommand("calibrate", "Identify and calibrate: calibration.json, frames.csv, stars.csv");
  auto a = std::make_shared<CalibrateArgs>();
  AddCalibrateArgs(sub, a.get());
  return {sub, [a]() { return RunCalibration(*a, false); }};
}

Command AddRun(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "run", "Whole chain on a manifest: detect -> identify -> calibrate -> analyses -> report.html (resumable)");
  auto a = std::make_shared<CalibrateArgs>();
  AddCalibrateArgs(sub, a.get());
  AddAnalysisArgs(sub, &a->analysis);
  sub->add_flag("--no-analyses", a->no_analyses, "Skip the series analyses (analysis/*, temperature model)");
  return {sub, [a]() { return RunCalibration(*a, true); }};
}

Command AddAttitude(CLI::App& app) {
  auto* sub = app.add_subcommand("attitude", "Attitudes and residuals of every frame with a fixed calibration");
  struct Args {
    std::string manifest, out, calibration, ground_models = "calibration";
    // The attitude fit of the hold-out's held-out frame, same defaults (pipeline/holdout.h).
    double outlier_sigma = pipeline::HoldoutOptions{}.outlier_sigma;
    double sigma_floor_px = pipeline::HoldoutOptions{}.sigma_floor_px;
    IdentifyArgs id;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("manifest", a->manifest, "Series manifest (JSON)")->required();
  sub->add_option("--calibration", a->calibration, "calibration.json")->required()->check(CheckReadableFile);
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--ground-models", a->ground_models,
                  "calibration: apply the calibration's estimated refraction and pixel-phase correction "
                  "(when it has them; frames of the same night and camera); none: apply neither")
      ->check(CLI::IsMember({"calibration", "none"}));
  sub->add_option("--outlier-sigma", a->outlier_sigma,
                  "Reject stars beyond this many robust sigmas of a frame's residuals (0 = keep all)")
      ->check(CLI::Range(0.0, 100.0))->capture_default_str();
  sub->add_option("--sigma-floor-px", a->sigma_floor_px, "Per-star sigma floor (px) of the attitude fits")
      ->check(CLI::Range(0.0, 10.0))->capture_default_str();
  AddIdentifyArgs(sub, &a->id);
  Runner run = [a]() {
    const series::Manifest m = ReadManifestForCommand(a->manifest);
    const Calibration calibration = Calibration::Load(a->calibration);
    const camera::CameraModel& cam = calibration.camera();
    if (cam.sensor.width_px != m.camera.width_px || cam.sensor.height_px != m.camera.height_px)
      throw InputError(a->calibration, "image size differs from the manifest's camera");
    GroundModels ground;
    if (a->ground_models == "calibration") ground = calibration.ground_models();
    if (ground.refraction.estimated && m.site)
      throw InputError(a->calibration, "has a refraction estimated from the stars, but " + m.path +
                                           " gives a site whose refraction is applied already (--ground-models none)");
    const catalog::Catalog cat = LoadCatalogFor(m, a->id.quiet);
    pipeline::IdentifyOptions io = MakeIdentifyOptions(a->id);
    io.camera = cam;
    io.guided.fit_focal_length = false;
    ProgressPrinter progress("attitude", a->id.quiet);
    pipeline::IdentifyOutcome outcome;
    auto reports = pipeline::IdentifyFrames(m, cat, io, std::ref(progress), &outcome);
    for (const auto& w : outcome.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    RequireIdentifiedFrame(reports, m.path);
    std::vector<int> frame_of_report;
    auto frames = pipeline::CalibrationFrames(reports, &frame_of_report);
    for (auto& frame : frames) calibrate::ApplyGroundModels(ground, &frame);
    if (ground.refraction.estimated)
      std::printf("applied the calibration's refraction: A = %.2f\" toward the zenith RA %.4f, Dec %.4f deg\n",
                  ground.refraction.a_rad * kRadToArcsec, ground.refraction.ZenithRaDeg(),
                  ground.refraction.ZenithDecDeg());
    if (ground.pixel_phase.estimated)
      std::printf("applied the calibration's pixel-phase correction (%zu + %zu harmonics)\n",
                  ground.pixel_phase.x_sin_px.size(), ground.pixel_phase.y_sin_px.size());
    const calibrate::CalibrationResult result =
        pipeline::SolveAttitudesWithFixedCamera(frames, cam, a->outlier_sigma, a->sigma_floor_px);
    const int n = result.fit.observations;
    for (size_t i = 0; i < reports.size(); ++i)
      if (frame_of_report[i] >= 0) reports[i].solution = result.frames[frame_of_report[i]];
    MakeDirectories(a->out);
    WriteFrameTables(a->out, reports, &result, frame_of_report);
    if (pipeline::WriteHotPixelsCsv(a->out, &outcome.masks))
      std::printf("%s\n", pipeline::SeriesMasksLine(outcome.masks).c_str());
    std::printf("%s; residual RMS %.4f um (%.4f px) per axis over %d stars, %d rejected\n",
                IdentificationSummary(reports).c_str(), result.fit.residual_rms_um,
                result.fit.residual_rms_um / cam.sensor.pixel_pitch_um, n, result.fit.rejected);
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
