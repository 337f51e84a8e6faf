#include "starcal/pipeline/run.h"

#include "starcal/core/memory_info.h"
#include "starcal/pipeline/memory_estimate.h"

#include <cmath>

#include <fmt/format.h>

#include "starcal/analysis/field_fill.h"
#include "starcal/astrometry/utc_time.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibration/calibration_schema.h"
#include "starcal/calibrate/stepwise_calibration.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"

namespace starcal::pipeline {
namespace {

constexpr int kDefaultStepwiseIterations = 3;

bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

// Frame contexts of the analyses from the manifest: time since the first frame, platform angle.
std::vector<analysis::FrameContext> FrameContexts(const series::Manifest& m,
                                                  const std::vector<calibrate::CalibrationFrame>& frames) {
  std::map<std::string, const series::FrameSpec*> spec_of;
  for (const auto& f : m.frames) spec_of[f.id] = &f;
  std::vector<analysis::FrameContext> contexts;
  for (const auto& f : frames) {
    analysis::FrameContext c;
    const auto it = spec_of.find(f.frame_id);
    if (it != spec_of.end()) {
      c.time_s = astrometry::SecondsBetween(m.frames.front().time, it->second->time);
      c.platform_angle_deg = it->second->platform_angle_deg;
    }
    contexts.push_back(c);
  }
  return contexts;
}

}  // namespace

const char* CalibrationMethodName(CalibrationMethod method) {
  return method == CalibrationMethod::kJoint ? "joint" : "stepwise";
}

const char* RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kCauchy: return "cauchy";
    case RobustLoss::kNone: return "none";
  }
  return "?";
}

bool RobustLossFromName(const std::string& name, RobustLoss* loss) {
  for (RobustLoss l : {RobustLoss::kHuber, RobustLoss::kCauchy, RobustLoss::kNone})
    if (name == RobustLossName(l)) {
      *loss = l;
      return true;
    }
  return false;
}

bool CalibrationOptions::IsValid(std::string* error) const {
  if (distortion_degree < 0 || distortion_degree > 8) return Fail(error, "distortion degree must be in [0, 8]");
  if (!(outlier_sigma >= 2.0 && outlier_sigma <= 100.0)) return Fail(error, "outlier sigma must be in [2, 100]");
  if (!(sigma_floor_px >= 0.0 && sigma_floor_px <= 10.0)) return Fail(error, "sigma floor must be in [0, 10] px");
  if (pixel_phase_harmonics < 0 || pixel_phase_harmonics > 8) return Fail(error, "pixel-phase harmonics must be in [0, 8]");
  if (selection_threads < 1 || selection_threads > 1024) return Fail(error, "selection threads must be in [1, 1024]");
  if (refraction_zenith_start_icrs) {
    if (refraction != RefractionMode::kEstimate) return Fail(error, "a refraction zenith start needs the refraction estimate");
    if (!refraction_zenith_start_icrs->allFinite() || std::abs(refraction_zenith_start_icrs->norm() - 1.0) > 1e-9)
      return Fail(error, "the refraction zenith start must be a unit vector");
  }
  if (select_ground_models) {
    if (!select_degree) return Fail(error, "the ground models are chosen together with the degree");
    if (sigma_floor_px > 0 || pixel_phase_harmonics > 0 || refraction != RefractionMode::kNone)
      return Fail(error, "the ground models are either chosen by the data or given, not both");
  }
  if (method == CalibrationMethod::kStepwise) {
    if (select_degree) return Fail(error, "the model choice by the data is for the joint method; give the stepwise degree");
    // What the paper's steps do not have is refused, not silently replaced by the joint fit.
    if (distortion_degree < 1)
      return Fail(error, "the stepwise method fits the distortion in its step 4: it needs distortion degree >= 1 "
                         "(a pinhole calibration is --method joint --distortion-degree 0)");
    if (loss) return Fail(error, "the robust loss is an option of the joint method; the stepwise method rejects outliers");
    if (sigma_floor_px > 0) return Fail(error, "the sigma floor is an option of the joint method, not of stepwise");
    if (pixel_phase_harmonics > 0) return Fail(error, "the pixel-phase estimate needs the joint method");
    if (refraction == RefractionMode::kEstimate) return Fail(error, "the refraction estimate needs the joint method");
    if (stepwise_iterations && (*stepwise_iterations < 0 || *stepwise_iterations > 50))
      return Fail(error, "stepwise iterations must be in [0, 50]");
  } else {
    if (stepwise_iterations) return Fail(error, "stepwise iterations are an option of the stepwise method");
    if (pixel_phase_harmonics > 0 && distortion_degree < 1)
      return Fail(error, "the pixel-phase estimate needs distortion degree >= 1");
  }
  return true;
}

bool RunOptions::IsValid(std::string* error) const {
  if (!identify.IsValid(error) || !calibration.IsValid(error)) return false;
  if (analyses) {
    if (analysis_dir.empty()) return Fail(error, "the analyses need a folder to write into");
    if (!analysis.IsValid(error)) return false;
  }
  return true;
}

namespace {

// The model selection's options: the ground models chosen only when none is given, refraction only
// without a site, the degree capped by the field fill of the frames' identified stars.
calibrate::ModelSelectionOptions SelectionOptionsFor(const CalibrationOptions& o, bool has_site,
                                                     const camera::SensorGeometry& sensor,
                                                     const std::vector<calibrate::CalibrationFrame>& frames) {
  calibrate::ModelSelectionOptions s;
  s.ground_models = o.select_ground_models;
  s.refraction_allowed = !has_site;
  s.num_threads = o.selection_threads;
  const analysis::FillGrid grid;
  analysis::CellCollector cells(sensor, grid);
  for (const auto& f : frames)
    for (const auto& st : f.stars) cells.Add(st.measured_px);
  s.field_fill = analysis::FieldFill(cells.Cells(), grid);
  return s;
}

}  // namespace

calibrate::JointOptions JointOptionsFor(const CalibrationOptions& o) {
  calibrate::JointOptions j;
  j.distortion_degree = o.distortion_degree;
  j.loss = RobustLossName(o.loss.value_or(RobustLoss::kHuber));
  j.outlier_threshold = o.outlier_sigma;
  j.refraction.estimate = o.refraction == RefractionMode::kEstimate;
  if (o.refraction_zenith_start_icrs) j.refraction.zenith_start_icrs = *o.refraction_zenith_start_icrs;
  j.sigma_floor_px = o.sigma_floor_px;
  j.pixel_phase_harmonics = o.pixel_phase_harmonics;
  // The joint solver's sums run over fixed chunks of frames added in order, so any thread
  // count gives the same digits (joint_solver_solve.cc).
  j.num_threads = o.selection_threads;
  return j;
}

Calibrator MakeCalibrator(const CalibrationOptions& o, const series::Manifest& m, double focal_start_mm,
                          std::shared_ptr<std::optional<calibrate::ModelSelection>> first_selection) {
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError(why);
  if (o.refraction == RefractionMode::kEstimate && m.site)
    throw OptionsError("the refraction estimate is for ground frames without a site; " + m.path +
                       " gives a site, whose refraction the apparent places apply already");
  // Run() passes the manifest with its parity resolved (parity.h); auto here calibrates as normal.
  const camera::SensorGeometry sensor =
      SensorOf(m, m.camera.parity == Parity::kFlipped ? Parity::kFlipped : Parity::kNormal);
  if (o.method == CalibrationMethod::kJoint) {
    const calibrate::JointOptions j = JointOptionsFor(o);
    if (!o.select_degree)
      return [sensor, focal_start_mm, j](const std::vector<calibrate::CalibrationFrame>& frames) {
        return calibrate::CalibrateJoint(frames, sensor, focal_start_mm, j);
      };
    const bool has_site = m.site.has_value();
    return [sensor, focal_start_mm, j, o, has_site, first_selection](const std::vector<calibrate::CalibrationFrame>& frames) {
      calibrate::ModelSelection s =
          calibrate::SelectJointModel(frames, sensor, focal_start_mm, j, SelectionOptionsFor(o, has_site, sensor, frames));
      const calibrate::JointOptions chosen = s.chosen;
      if (first_selection && !*first_selection) *first_selection = std::move(s);
      ReturnFreedMemory();
      return calibrate::CalibrateJoint(frames, sensor, focal_start_mm, chosen);
    };
  }
  calibrate::StepwiseOptions s;
  s.distortion_degree = o.distortion_degree;
  s.iterations = o.stepwise_iterations.value_or(kDefaultStepwiseIterations);
  s.outlier_threshold = o.outlier_sigma;
  return [sensor, focal_start_mm, s](const std::vector<calibrate::CalibrationFrame>& frames) {
    return calibrate::CalibrateStepwise(frames, sensor, focal_start_mm, s);
  };
}

std::vector<calibrate::FrameReport> WithCalibrationOutcome(std::vector<calibrate::FrameReport> reports,
                                                           const calibrate::CalibrationResult& result,
                                                           const std::vector<int>& frame_of_report) {
  std::vector<calibrate::FrameReport> out = std::move(reports);
  for (size_t i = 0; i < out.size(); ++i) {
    const int k = frame_of_report[i];
    if (k < 0) continue;
    out[i].solution = result.frames[k];
    if (!result.frames[k].used) {
      out[i].status = calibrate::FrameStatus::kRejected;
      out[i].reason = result.frames[k].reason;
    }
  }
  return out;
}

const std::vector<identify::StarObservation>& RunResult::IdentifiedStars(size_t report) const {
  return calibrate::IdentifiedStars(reports, report, &frames, frame_of_report);
}

nlohmann::json RunResult::CalibrationJson(const nlohmann::json& provenance) const {
  nlohmann::json j = calibrate::CalibrationJson(calibration, frames, provenance);
  if (analyses && analyses->temperature_model)
    j[schema::temperature_model::kBlock] = analysis::TemperatureModelJson(*analyses->temperature_model);
  if (analyses && analyses->colour_model) j[schema::colour_model::kBlock] = *analyses->colour_model;
  if (model_selection) j["fit"]["model_selection"] = calibrate::ModelSelectionJson(*model_selection);
  return j;
}

RunResult Run(const RunOptions& options, const series::Manifest& manifest, const catalog::Catalog& catalog,
              const RunHooks& hooks) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError(why);
  CheckRunMemory(manifest, options.memory_budget_bytes);  // a series too large is refused before any work
  RunResult out;
  IdentifyOutcome identify_outcome;
  std::vector<calibrate::FrameReport> identified =
      hooks.resume ? IdentifyFramesResumable(manifest, catalog, options.identify, *hooks.resume, hooks.resume_batch,
                                             nullptr, hooks.identify_progress, &identify_outcome)
                   : IdentifyFrames(manifest, catalog, options.identify, hooks.identify_progress, &identify_outcome);
  out.masks = identify_outcome.masks;
  out.warnings.insert(out.warnings.end(), identify_outcome.warnings.begin(), identify_outcome.warnings.end());
  out.parity = ResolveParity(manifest, &identified);
  series::Manifest resolved = manifest;
  resolved.camera.parity = out.parity.parity;
  if (hooks.on_identified) hooks.on_identified(identified);
  // Only the frames hold the identified stars of the reports they came from (a long series
  // would otherwise keep them twice): RunResult::IdentifiedStars.
  out.frames = TakeCalibrationFrames(&identified, &out.frame_of_report);
  ReturnFreedMemory();  // (what the identification threads freed stays in their arenas otherwise)
  out.focal_start_mm = MeanIdentifiedFocalLengthMm(identified, series::StartingFocalLengthMm(manifest.camera));
  if (!manifest.camera.focal_length_mm) {
    int n_identified = 0;
    for (const auto& r : identified) n_identified += r.status == calibrate::FrameStatus::kOk && r.identification.ok;
    out.notes.push_back(n_identified ? fmt::format("focal length {:.2f} mm identified in {} frames",
                                                   out.focal_start_mm, n_identified)
                                     : "focal length not identified: no frame identified");
  }
  auto selection = std::make_shared<std::optional<calibrate::ModelSelection>>();
  const Calibrator calibrator = MakeCalibrator(options.calibration, resolved, out.focal_start_mm, selection);
  const auto begin_step = [&](const std::string& step) {
    return hooks.begin_step ? hooks.begin_step(step) : std::shared_ptr<void>();
  };
  {
    const auto step = begin_step(std::string(CalibrationMethodName(options.calibration.method)) + " fit");
    out.calibration = calibrator(out.frames);
  }
  out.model_selection = *selection;
  ReturnFreedMemory();
  out.distortion_degree = out.model_selection ? out.model_selection->chosen.distortion_degree
                                              : options.calibration.distortion_degree;
  if (out.model_selection) out.warnings.insert(out.warnings.end(), out.model_selection->warnings.begin(),
                                               out.model_selection->warnings.end());
  // The calibrated reports' stars stay in their frames (RunResult::IdentifiedStars).
  out.reports = WithCalibrationOutcome(std::move(identified), out.calibration, out.frame_of_report);
  if (options.analyses) {
    if (out.distortion_degree < 1) {
      out.warnings.push_back("analyses skipped: they need distortion degree >= 1");
    } else {
      analysis::AnalysisInput in;
      in.frames = &out.frames;
      in.result = &out.calibration;
      in.focal_start_mm = out.focal_start_mm;
      in.contexts = FrameContexts(manifest, out.frames);
      analysis::AnalysisOptions ao = options.analysis;
      ao.series_fit.distortion_degree = out.distortion_degree;
      const auto step = begin_step("analyses");
      out.analyses = analysis::RunAnalyses(in, ao, options.analysis_dir);
    }
  }
  if (options.holdout) {
    int folds_done = 0;
    const int folds = static_cast<int>(out.frames.size());
    const Calibrator counted = [&](const std::vector<calibrate::CalibrationFrame>& training) {
      if (hooks.holdout_progress) hooks.holdout_progress(folds_done++, folds);
      return calibrator(training);
    };
    out.holdout = RunHoldout(out.frames, counted);
    if (hooks.holdout_progress) hooks.holdout_progress(folds, folds);
  }
  return out;
}

std::vector<std::string> WriteRunOutputs(const RunResult& r, const std::string& out_dir, const nlohmann::json& provenance,
                                         double pixel_pitch_um) {
  MakeDirectories(out_dir);
  WriteFileAtomic(out_dir + "/calibration.json", r.CalibrationJson(provenance).dump(2) + "\n");
  WriteFileAtomic(out_dir + "/frames.csv", calibrate::FramesCsv(r.reports, &r.frames, r.frame_of_report));
  calibrate::WriteStarsCsv(out_dir + "/stars.csv", r.reports, &r.calibration, r.frame_of_report, &r.frames);
  std::vector<std::string> written = {"calibration.json", "frames.csv", "stars.csv"};
  SeriesMasks masks = r.masks;
  if (WriteHotPixelsCsv(out_dir, &masks)) written.push_back("hot_pixels.csv");
  if (r.holdout) {
    WriteFileAtomic(out_dir + "/holdout.csv", HoldoutCsv(*r.holdout));
    WriteFileAtomic(out_dir + "/holdout.json", HoldoutJson(*r.holdout).dump(2) + "\n");
    WriteFileAtomic(out_dir + "/holdout_stars.csv", HoldoutStarsCsv(*r.holdout, r.frames, pixel_pitch_um));
    for (const char* f : {"holdout.csv", "holdout.json", "holdout_stars.csv"}) written.push_back(f);
  }
  return written;
}

}  // namespace starcal::pipeline
