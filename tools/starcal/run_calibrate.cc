// starcal calibrate / run / attitude: identify, calibrate (stepwise or joint), write outputs.
#include <cmath>
#include <cstdio>

#include <fmt/format.h>

#include "analysis_args.h"
#include "commands.h"
#include "common.h"
#include "step_progress.h"
#include "identify_args.h"
#include "starcal/analysis/field_fill.h"
#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/ground_models.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/stepwise_calibration.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/holdout.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/report/report.h"
#include "starcal/pipeline/resume.h"
#include "starcal/sim/simulator.h"

namespace starcal::cli {

namespace {

struct CalibrateArgs {
  std::string manifest, out, method = "joint", truth, loss = "huber";
  int degree = 5, stepwise_iterations = 3;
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
};

void AddCalibrateArgs(CLI::App* sub, CalibrateArgs* a) {
  sub->add_option("manifest", a->manifest, "Series manifest (JSON)")->required();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--method", a->method, "joint (all frames at once, Ceres) or stepwise (the paper's steps)")
      ->check(CLI::IsMember({"joint", "stepwise"}))->capture_default_str();
  sub->add_option("--distortion-degree", a->degree, "Degree of the distortion polynomials (0 = pinhole)")
      ->check(CLI::Range(0, 8))->capture_default_str();
  sub->add_option("--loss", a->loss, "Robust loss of the joint fit: huber, cauchy, none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}))->capture_default_str();
  sub->add_option("--outlier-sigma", a->outlier_sigma, "Reject stars beyond this many robust sigmas")
      ->check(CLI::Range(2.0, 100.0))->capture_default_str();
  sub->add_option("--stepwise-iterations", a->stepwise_iterations, "Stepwise: repetitions of steps 3-4")
      ->check(CLI::Range(0, 50))->capture_default_str();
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
  sub->add_option("--truth", a->truth, "truth.json of a simulation: writes accuracy.json")->check(CLI::ExistingFile);
  AddIdentifyArgs(sub, &a->id);
}

nlohmann::json CalibrateArgsJson(const CalibrateArgs& a) {
  nlohmann::json j = IdentifyArgsJson(a.id);
  j["method"] = a.method;
  j["distortion_degree"] = a.degree;
  j["loss"] = a.loss;
  j["outlier_sigma"] = a.outlier_sigma;
  j["stepwise_iterations"] = a.stepwise_iterations;
  j["refraction"] = a.refraction;
  if (!a.refraction_zenith_deg.empty()) j["refraction_zenith_deg"] = a.refraction_zenith_deg;
  j["sigma_floor_px"] = a.sigma_floor_px;
  j["pixel_phase"] = a.pixel_phase;
  return j;
}

// Leave-one-frame-out cross-validation: holdout.csv, holdout.json, holdout_stars.csv; prints a summary.
void RunAndWriteHoldout(const std::vector<calibrate::CalibrationFrame>& frames, const pipeline::Calibrator& calibrator,
                        const std::string& out, double pitch_um, bool quiet) {
  ProgressPrinter progress("hold-out", quiet);
  int folds_done = 0;
  const int folds = static_cast<int>(frames.size());
  const pipeline::Calibrator counted = [&](const std::vector<calibrate::CalibrationFrame>& training) {
    progress(folds_done++, folds);
    return calibrator(training);
  };
  const pipeline::HoldoutSummary h = pipeline::RunHoldout(frames, counted);
  progress(folds, folds);
  WriteFileAtomic(out + "/holdout.csv", pipeline::HoldoutCsv(h));
  WriteFileAtomic(out + "/holdout.json", pipeline::HoldoutJson(h).dump(2) + "\n");
  WriteFileAtomic(out + "/holdout_stars.csv", pipeline::HoldoutStarsCsv(h, frames, pitch_um));
  std::printf("hold-out: %d/%d folds; held-out residual RMS %.4f px per axis; f spread %.3f px (mean %.4f mm), "
              "x0 spread %.3f px, y0 spread %.3f px\n",
              h.folds_ok, static_cast<int>(h.folds.size()), h.heldout_rms_px, h.f_spread_px, h.f_mean_mm,
              h.x0_spread_px, h.y0_spread_px);
  for (const auto& f : h.folds)
    if (!f.ok) std::fprintf(stderr, "hold-out fold %d (%s) failed: %s\n", f.fold, f.frame_id.c_str(), f.reason.c_str());
}

int RunCalibration(const CalibrateArgs& a, bool full_run) {
  const series::Manifest m = series::ReadManifest(a.manifest);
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
  const auto reports = resume ? pipeline::IdentifyFramesResumable(m, cat, MakeIdentifyOptions(a.id), *resume,
                                                                  std::max(8, 4 * a.id.threads), nullptr,
                                                                  std::ref(progress))
                              : pipeline::IdentifyFrames(m, cat, MakeIdentifyOptions(a.id), std::ref(progress));
  if (!a.id.quiet) std::fprintf(stderr, "%s\n", IdentificationSummary(reports).c_str());
  for (const auto& r : reports)
    if (r.status != "ok") std::fprintf(stderr, "skipped frame %s: %s\n", r.frame_id.c_str(), r.reason.c_str());
  std::vector<int> frame_of_report;
  const auto frames = pipeline::CalibrationFrames(reports, &frame_of_report);
  const camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  const double f0 = pipeline::MeanIdentifiedFocalLengthMm(reports, m.camera.focal_length_mm);
  const pipeline::Calibrator calibrator = [&](const std::vector<calibrate::CalibrationFrame>& fr) {
    if (a.method == "joint" || a.degree == 0) {
      calibrate::JointOptions o;
      o.distortion_degree = a.degree;
      o.loss = a.loss;
      o.outlier_threshold = a.outlier_sigma;
      o.refraction.estimate = a.refraction == "estimate";
      o.sigma_floor_px = a.sigma_floor_px;
      o.pixel_phase_harmonics = a.pixel_phase;
      if (o.refraction.estimate && m.site)
        throw OptionsError("--refraction estimate: the manifest gives a site, whose refraction is already applied");
      if (!a.refraction_zenith_deg.empty()) {
        if (!o.refraction.estimate) throw OptionsError("--refraction-zenith-deg needs --refraction estimate");
        const double ra = a.refraction_zenith_deg[0] * kDegToRad, dec = a.refraction_zenith_deg[1] * kDegToRad;
        if (!std::isfinite(ra) || !(std::abs(dec) <= kPi / 2))
          throw OptionsError("--refraction-zenith-deg: Dec must lie in [-90, 90] deg");
        o.refraction.zenith_start_icrs = UnitVectorFromRaDec(ra, dec);
      }
      // One Ceres thread: its multi-threaded cost/gradient/Schur sums depend on the thread
      // schedule, which changed the last digits of calibration.json between --threads 1 and 2.
      o.num_threads = 1;
      return calibrate::CalibrateJoint(fr, sensor, f0, o);
    }
    if (a.refraction == "estimate") throw OptionsError("--refraction estimate needs --method joint");
    if (a.pixel_phase > 0) throw OptionsError("--pixel-phase needs --method joint");
    calibrate::StepwiseOptions o;
    o.distortion_degree = a.degree;
    o.iterations = a.stepwise_iterations;
    o.outlier_threshold = a.outlier_sigma;
    return calibrate::CalibrateStepwise(fr, sensor, f0, o);
  };
  const calibrate::CalibrationResult result = [&] {
    StepProgress step(a.method + " fit", a.id.quiet);
    return calibrator(frames);
  }();
  MakeDirectories(a.out);
  // `run`: the series analyses (docs/analyses.md) into <out>/analysis, before calibration.json,
  // which gets their temperature model.
  std::optional<analysis::AnalysisOutcome> analyses;
  if (full_run && !a.no_analyses) {
    if (a.degree < 1)
      std::fprintf(stderr, "analyses skipped: they need --distortion-degree >= 1\n");
    else
      analyses = RunSeriesAnalyses(m, frames, result, f0, MakeAnalysisOptions(a.analysis, a.degree), a.out, a.id.quiet);
  }
  const std::vector<calibrate::FrameReport> out_reports = WithCalibrationOutcome(reports, result, frame_of_report);
  nlohmann::json options = CalibrateArgsJson(a);
  if (analyses) AddAnalysisArgsJson(a.analysis, &options);
  nlohmann::json calibration = calibrate::CalibrationJson(result, frames, Provenance(CommandLine(), options, &m));
  if (analyses && analyses->temperature_model)
    calibration["temperature_model"] = analysis::TemperatureModelJson(*analyses->temperature_model);
  if (analyses && analyses->colour_model) calibration["colour_model"] = *analyses->colour_model;
  WriteFileAtomic(a.out + "/calibration.json", calibration.dump(2) + "\n");
  WriteFrameTables(a.out, out_reports, &result, frame_of_report);
  const double pitch = m.camera.pixel_pitch_um;
  std::printf("%s calibration of %d frames (%d stars used, %d rejected) in %.2f s\n", result.method.c_str(),
              static_cast<int>(frames.size()), result.fit.observations, result.fit.rejected, result.fit.seconds);
  const auto& s0 = result.series.front();
  std::printf("  f  = %.6f mm +- %.3f um\n", result.camera.focal_length_mm, s0.sigma_f_mm * 1e3);
  std::printf("  x0 = %.3f px (%+.2f um) +- %.3f um, y0 = %.3f px (%+.2f um) +- %.3f um\n",
              result.camera.principal_point_px().x(), result.camera.principal_point_mm.x() * 1e3, s0.sigma_u_mm * 1e3,
              result.camera.principal_point_px().y(), result.camera.principal_point_mm.y() * 1e3, s0.sigma_v_mm * 1e3);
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
    std::vector<Eigen::Vector2d> used_px;
    for (const auto& st : result.stars)
      if (st.used) used_px.push_back(frames[st.frame].stars[st.star].measured_px);
    const analysis::FillGrid grid;
    const double kf = analysis::FieldFill(analysis::CellsOfPoints(sensor, grid, used_px), grid);
    const Eigen::Vector3d sig = used ? Eigen::Vector3d((sig2 / used).cwiseSqrt() * kRadToArcsec) : Eigen::Vector3d::Zero();
    std::printf("  attitude 1-sigma per frame (x, y, z) = (%.4f, %.4f, %.4f)\"; field fill K_f = %.3f (%dx%d cells)\n",
                sig.x(), sig.y(), sig.z(), kf, grid.cols, grid.rows);
    int skipped = 0;
    for (const auto& r : reports) skipped += r.status != "ok" ? 1 : 0;
    std::printf("  frames: %d used, %d rejected by the fit, %d not identified or unreadable (reasons in frames.csv)\n",
                used, rejected_frames, skipped);
  }
  if (!a.truth.empty()) {
    const sim::Truth truth = sim::ReadTruth(a.truth);
    std::vector<Eigen::Quaterniond> true_att;
    for (const auto& f : frames) {
      const auto it = std::find(truth.frame_ids.begin(), truth.frame_ids.end(), f.frame_id);
      if (it == truth.frame_ids.end()) throw InputError(a.truth, "no truth for frame " + f.frame_id);
      true_att.push_back(truth.cam_from_icrs[it - truth.frame_ids.begin()]);
    }
    // Per series: its own x0, y0, f against the truth at the series' mean true f (f follows the
    // temperature); frames of other series are left out. Pooled: RMS over series (frame-weighted
    // for attitudes), max of the maxima.
    calibrate::TruthComparison cmp;
    nlohmann::json per_series = nlohmann::json::array();
    Eigen::Vector3d att_err2 = Eigen::Vector3d::Zero(), att_sig2 = Eigen::Vector3d::Zero();
    double map2 = 0, x02 = 0, y02 = 0, f2 = 0;
    for (const auto& si : result.series) {
      calibrate::CalibrationResult one = result;
      one.camera.focal_length_mm = si.focal_length_mm;
      one.camera.principal_point_mm = {si.principal_point_u_mm, si.principal_point_v_mm};
      double fsum = 0;
      int n = 0;
      for (size_t k = 0; k < frames.size(); ++k) {
        if (frames[k].series != si.series && result.series.size() > 1) {
          one.frames[k].used = false;
          continue;
        }
        const auto it = std::find(truth.frame_ids.begin(), truth.frame_ids.end(), frames[k].frame_id);
        fsum += truth.focal_length_mm[it - truth.frame_ids.begin()];
        ++n;
      }
      if (n == 0) continue;
      camera::CameraModel true_cam = truth.camera;
      true_cam.focal_length_mm = fsum / n;
      const auto c = calibrate::CompareWithTruth(one, true_cam, true_att, std::max(1, a.degree));
      per_series.push_back({{"series", si.series}, {"frames", c.frames}, {"mapping_error_rms_um", c.mapping_rms_um},
                            {"mapping_error_max_um", c.mapping_max_um}, {"x0_error_um", c.x0_error_um},
                            {"y0_error_um", c.y0_error_um}, {"f_error_um", c.f_error_um}});
      map2 += c.mapping_rms_um * c.mapping_rms_um;
      cmp.mapping_max_um = std::max(cmp.mapping_max_um, c.mapping_max_um);
      att_err2 += c.attitude_error_rms_arcsec.cwiseAbs2() * c.frames;
      att_sig2 += c.attitude_sigma_rms_arcsec.cwiseAbs2() * c.frames;
      cmp.frames += c.frames;
      x02 += c.x0_error_um * c.x0_error_um, y02 += c.y0_error_um * c.y0_error_um, f2 += c.f_error_um * c.f_error_um;
    }
    const double ns = std::max<size_t>(1, per_series.size());
    cmp.mapping_rms_um = std::sqrt(map2 / ns);
    if (cmp.frames > 0) {
      cmp.attitude_error_rms_arcsec = (att_err2 / cmp.frames).cwiseSqrt();
      cmp.attitude_sigma_rms_arcsec = (att_sig2 / cmp.frames).cwiseSqrt();
    }
    // One series: its signed errors; several: their RMS over the series.
    cmp.x0_error_um = per_series.size() == 1 ? per_series[0]["x0_error_um"].get<double>() : std::sqrt(x02 / ns);
    cmp.y0_error_um = per_series.size() == 1 ? per_series[0]["y0_error_um"].get<double>() : std::sqrt(y02 / ns);
    cmp.f_error_um = per_series.size() == 1 ? per_series[0]["f_error_um"].get<double>() : std::sqrt(f2 / ns);
    nlohmann::json acc = {
        {"mapping_error_rms_um", cmp.mapping_rms_um},
        {"mapping_error_max_um", cmp.mapping_max_um},
        {"attitude_error_rms_arcsec", {cmp.attitude_error_rms_arcsec.x(), cmp.attitude_error_rms_arcsec.y(), cmp.attitude_error_rms_arcsec.z()}},
        {"attitude_sigma_rms_arcsec", {cmp.attitude_sigma_rms_arcsec.x(), cmp.attitude_sigma_rms_arcsec.y(), cmp.attitude_sigma_rms_arcsec.z()}},
        {"x0_error_um", cmp.x0_error_um}, {"y0_error_um", cmp.y0_error_um}, {"f_error_um", cmp.f_error_um},
        {"residual_rms_um", result.fit.residual_rms_um}, {"expected_rms_um", result.fit.expected_rms_um},
        {"residual_rms_uncorrected_um", result.fit.residual_rms_uncorrected_um},
        {"frames", cmp.frames}, {"method", result.method}, {"seconds", result.fit.seconds},
        {"series", per_series}};
    WriteFileAtomic(a.out + "/accuracy.json", acc.dump(2) + "\n");
    std::printf("  vs truth: mapping error RMS %.4f um, max %.4f um; attitude error RMS (x, y, z) = "
                "(%.4f, %.4f, %.4f)\" vs predicted (%.4f, %.4f, %.4f)\"; x0 %+.3f um, y0 %+.3f um, f %+.3f um\n",
                cmp.mapping_rms_um, cmp.mapping_max_um, cmp.attitude_error_rms_arcsec.x(),
                cmp.attitude_error_rms_arcsec.y(), cmp.attitude_error_rms_arcsec.z(),
                cmp.attitude_sigma_rms_arcsec.x(), cmp.attitude_sigma_rms_arcsec.y(),
                cmp.attitude_sigma_rms_arcsec.z(), cmp.x0_error_um, cmp.y0_error_um, cmp.f_error_um);
  }
  if (a.holdout) RunAndWriteHoldout(frames, calibrator, a.out, m.camera.pixel_pitch_um, a.id.quiet);
  if (resume) pipeline::RemoveResumeCache(*resume);
  if (full_run) {  // the report; a missing Plotly.js is a warning for `run`
    try {
      const report::ReportSummary s = [&] {
        StepProgress step("report", a.id.quiet);
        return report::WriteReport(a.out, report::ReportOptions{});
      }();
      std::printf("report: %s (%d figures, %.1f MB; %zu notes)\n", s.path.c_str(), s.figures, s.bytes / 1e6,
                  s.notes.size());
      for (const auto& note : s.notes) std::printf("  report note: %s\n", note.c_str());
    } catch (const Error& e) {
      std::fprintf(stderr, "warning: no report.html: %s\n", e.what());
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
  sub->add_option("--calibration", a->calibration, "calibration.json")->required()->check(CLI::ExistingFile);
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
    const series::Manifest m = series::ReadManifest(a->manifest);
    const nlohmann::json cj = ReadJsonFile(a->calibration);
    const camera::CameraModel cam = camera::CameraModelFromJson(cj, a->calibration);
    if (cam.sensor.width_px != m.camera.width_px || cam.sensor.height_px != m.camera.height_px)
      throw InputError(a->calibration, "image size differs from the manifest's camera");
    calibrate::GroundModels ground;
    if (a->ground_models == "calibration") ground = calibrate::GroundModelsFromJson(cj, a->calibration);
    if (ground.refraction.estimated && m.site)
      throw InputError(a->calibration, "has a refraction estimated from the stars, but " + m.path +
                                           " gives a site whose refraction is applied already (--ground-models none)");
    const catalog::Catalog cat = LoadCatalogFor(m, a->id.quiet);
    pipeline::IdentifyOptions io = MakeIdentifyOptions(a->id);
    io.camera = cam;
    io.guided.fit_focal_length = false;
    ProgressPrinter progress("attitude", a->id.quiet);
    auto reports = pipeline::IdentifyFrames(m, cat, io, std::ref(progress));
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
    std::printf("%s; residual RMS %.4f um (%.4f px) per axis over %d stars, %d rejected\n",
                IdentificationSummary(reports).c_str(), result.fit.residual_rms_um,
                result.fit.residual_rms_um / cam.sensor.pixel_pitch_um, n, result.fit.rejected);
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
