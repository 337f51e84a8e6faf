#include "starcal/calibrate/model_selection.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "starcal/calibrate/fixed_camera_attitudes.h"
#include "starcal/calibrate/ground_models.h"
#include "starcal/calibrate/internal/joint_solver.h"
#include "starcal/calibrate/internal/task_pool.h"
#include "starcal/camera/gauge.h"
#include "starcal/core/error.h"

namespace starcal::calibrate {

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Held-out residuals of one fold: sum of squares (px^2, both axes) and kept stars.
struct HeldOutSum {
  double ss_px2 = 0.0;
  int stars = 0;
};

// The camera of `frame`'s series in `cal` (its own x0, y0, f; the shared distortion).
camera::CameraModel CameraOfSeries(const CalibrationResult& cal, const std::string& series) {
  camera::CameraModel cam = cal.camera;
  for (const auto& s : cal.series)
    if (s.series == series) {
      cam.principal_point_mm = {s.principal_point_u_mm, s.principal_point_v_mm};
      cam.focal_length_mm = s.focal_length_mm;
    }
  return cam;
}

// Fits the attitudes of the held-out frames with `cal` fixed (its ground models applied first).
HeldOutSum ScoreHeldOut(const CalibrationResult& cal, const internal::FrameRefs& heldout,
                        const ModelSelectionOptions& o) {
  HeldOutSum sum;
  const double pitch_um = cal.camera.sensor.pixel_pitch_um;
  for (const CalibrationFrame* frame : heldout) {
    CalibrationFrame f = *frame;
    ApplyGroundModels({cal.refraction, cal.pixel_phase}, &f);
    const CalibrationResult t = SolveAttitudesWithFixedCamera({f}, CameraOfSeries(cal, f.series),
                                                              o.heldout_outlier_sigma, o.heldout_sigma_floor_px);
    const FrameSolution& s = t.frames.front();
    if (!s.used) continue;
    const double rms_px = s.residual_rms_um / pitch_um;
    sum.ss_px2 += rms_px * rms_px * 2.0 * s.stars_used;
    sum.stars += s.stars_used;
  }
  return sum;
}

JointOptions WithModel(JointOptions o, const ModelCandidate& m) {
  o.distortion_degree = m.distortion_degree;
  o.sigma_floor_px = m.sigma_floor_px;
  o.pixel_phase_harmonics = m.pixel_phase_harmonics;
  o.refraction.estimate = m.refraction;
  return o;
}

std::string Describe(const ModelCandidate& m) {
  std::string s = fmt::format("degree {}", m.distortion_degree);
  if (m.sigma_floor_px > 0) s += fmt::format(", sigma floor {:g} px", m.sigma_floor_px);
  if (m.pixel_phase_harmonics > 0) s += fmt::format(", pixel phase {}", m.pixel_phase_harmonics);
  if (m.refraction) s += ", refraction estimated";
  return s;
}

// The frames split into folds (frame i in fold i mod K) and the training / held-out sets, by
// address into the series (which outlives them).
struct Folds {
  std::vector<internal::FrameRefs> training, heldout;
};

Folds MakeFolds(const std::vector<CalibrationFrame>& frames, int k) {
  Folds f;
  f.training.resize(k);
  f.heldout.resize(k);
  for (size_t i = 0; i < frames.size(); ++i)
    for (int fold = 0; fold < k; ++fold)
      (static_cast<int>(i) % k == fold ? f.heldout : f.training)[fold].push_back(&frames[i]);
  return f;
}

// The pooled score of a candidate from its folds' held-out sums (in fold order: the first
// failing fold's message is the reason, whatever the thread count).
void ScoreFromFolds(internal::TaskPool& pool, std::vector<std::future<HeldOutSum>>& folds, CandidateScore* c) {
  HeldOutSum total;
  bool failed = false;
  std::exception_ptr other;  // not a failed fit: rethrown once every fold has finished
  for (auto& f : folds) {
    try {
      const HeldOutSum s = pool.Get(f);
      total.ss_px2 += s.ss_px2;
      total.stars += s.stars;
    } catch (const SolveError& e) {
      if (!failed) c->reason = e.what();
      failed = true;
    } catch (...) {
      if (!other) other = std::current_exception();
    }
  }
  if (other) std::rethrow_exception(other);
  c->ok = !failed && total.stars > 0;
  if (!failed && !c->ok) c->reason = "no held-out star kept";
  c->heldout_stars = failed ? 0 : total.stars;
  c->score = c->ok ? std::sqrt(total.ss_px2 / (2.0 * total.stars)) : NAN;
}

// Cross-validated score of one candidate, each fold calibrated by CalibrateJoint (the folds on
// the pool's threads).
CandidateScore CrossValidate(const Folds& folds, const ModelCandidate& m, const camera::SensorGeometry& sensor,
                             double f0, const JointOptions& base, const ModelSelectionOptions& o,
                             internal::TaskPool& pool) {
  const auto t0 = Clock::now();
  CandidateScore c;
  c.model = m;
  std::vector<std::future<HeldOutSum>> sums;
  for (size_t k = 0; k < folds.training.size(); ++k)
    sums.push_back(pool.Submit<HeldOutSum>([&, k] {
      const CalibrationResult cal = internal::CalibrateJointOn(folds.training[k], sensor, f0, WithModel(base, m));
      return ScoreHeldOut(cal, folds.heldout[k], o);
    }));
  ScoreFromFolds(pool, sums, &c);
  c.seconds = SecondsSince(t0);
  return c;
}

// The all-frames solution of one degree that its folds start from.
struct FoldStart {
  std::vector<Eigen::Quaterniond> attitudes;
  std::vector<std::array<double, 3>> intrinsics;
  std::vector<double> coeffs;
  std::vector<bool> used;
};

// Degrees 1 .. max: one continuation on all frames (each degree started from the converged one
// below, the stars' rejections reset per degree); each fold then starts
// from the all-frames solution of the degree (attitudes, intrinsics, distortion, rejections) and
// refits its training frames in a few iterations (the problem is nearly linear there), on the
// pool's threads while the continuation goes on; scores of the degrees >= min.
std::vector<CandidateScore> CrossValidateDegrees(const std::vector<CalibrationFrame>& frames, const Folds& folds,
                                                 const ModelCandidate& m, int min_degree, int max_degree,
                                                 const camera::SensorGeometry& sensor, double f0,
                                                 const JointOptions& base, const ModelSelectionOptions& o,
                                                 internal::TaskPool& pool, double* unit_weight_sigma) {
  const int n = max_degree - min_degree + 1, k_folds = static_cast<int>(folds.training.size());
  std::vector<CandidateScore> out(n);
  std::vector<std::vector<std::future<HeldOutSum>>> sums(n);
  std::vector<std::shared_ptr<std::vector<double>>> fold_seconds(n);
  std::vector<double> fit_seconds(n, 0.0);
  JointOptions jo = WithModel(base, m);
  jo.distortion_degree = max_degree;
  jo.function_tolerance = o.continuation_function_tolerance;
  internal::JointSolver all(frames, sensor, f0, jo);
  std::vector<size_t> first_star(frames.size() + 1, 0);
  for (size_t i = 0; i < frames.size(); ++i) first_star[i + 1] = first_star[i] + frames[i].stars.size();
  JointOptions warm = jo;
  warm.max_iterations = o.fold_max_iterations;
  // The queued folds use this frame's locals: they finish before an exception leaves it.
  struct DrainOnUnwind {
    internal::TaskPool& pool;
    std::vector<std::vector<std::future<HeldOutSum>>>& sums;
    ~DrainOnUnwind() {
      for (auto& degree : sums)
        for (auto& f : degree)
          if (f.valid()) f.wait();
    }
  } drain{pool, sums};
  for (int d = 1; d <= max_degree; ++d) {
    const auto t0 = Clock::now();
    for (auto& p : all.stars_) p.used = true;
    all.Fit(d, d >= min_degree ? base.outlier_rounds : 0);
    if (m.refraction && d == min_degree) all.FitRefraction(base.outlier_rounds);
    if (d < min_degree) continue;
    const int c = d - min_degree;
    out[c].model = m;
    out[c].model.distortion_degree = d;
    unit_weight_sigma[c] = all.UnitWeightSigma();
    auto start = std::make_shared<FoldStart>();
    for (size_t i = 0; i < frames.size(); ++i) start->attitudes.push_back(all.Attitude(i));
    start->intrinsics = all.intrinsics();
    start->coeffs = all.coeffs();
    for (const auto& p : all.stars_) start->used.push_back(p.used);
    fit_seconds[c] = SecondsSince(t0);
    fold_seconds[c] = std::make_shared<std::vector<double>>(k_folds, 0.0);
    for (int k = 0; k < k_folds; ++k)
      sums[c].push_back(pool.Submit<HeldOutSum>([&, d, k, start, secs = fold_seconds[c]] {
        const auto tk = Clock::now();
        const internal::FrameRefs& training = folds.training[k];
        std::vector<size_t> kept;  // indices into `all`'s stars, in the training solver's order
        std::vector<size_t> training_index;  // into `frames`
        for (size_t i = 0; i < frames.size(); ++i)
          if (static_cast<int>(i) % k_folds != k) {
            training_index.push_back(i);
            for (size_t j = first_star[i]; j < first_star[i + 1]; ++j) kept.push_back(j);
          }
        internal::JointSolver fold(training, sensor, f0, m.refraction ? jo : warm);
        for (size_t t = 0; t < training_index.size(); ++t) fold.SetAttitude(t, start->attitudes[training_index[t]]);
        if (fold.intrinsics().size() == start->intrinsics.size()) fold.intrinsics() = start->intrinsics;
        for (size_t j = 0; j < kept.size(); ++j) fold.stars_[j].used = start->used[kept[j]];
        fold.Fit(d, 0, &start->coeffs);
        if (m.refraction) fold.FitRefraction(0);
        CalibrationResult cal;
        fold.FinishCameras(&cal);
        const HeldOutSum s = ScoreHeldOut(cal, folds.heldout[k], o);
        (*secs)[k] = SecondsSince(tk);
        return s;
      }));
  }
  for (int c = 0; c < n; ++c) {
    if (sums[c].empty()) continue;
    ScoreFromFolds(pool, sums[c], &out[c]);
    // The candidate's own work: its all-frames fit and its folds (they overlap other degrees).
    out[c].seconds = fit_seconds[c];
    for (double s : *fold_seconds[c]) out[c].seconds += s;
  }
  return out;
}

// BIC of every degree 1 .. max on all frames (one continuation).
std::vector<CandidateScore> InformationCriterionDegrees(const std::vector<CalibrationFrame>& frames, int min_degree,
                                                        int max_degree, const camera::SensorGeometry& sensor,
                                                        double f0, const JointOptions& base) {
  std::vector<CandidateScore> out;
  JointOptions jo = base;
  jo.distortion_degree = max_degree;
  internal::JointSolver solver(frames, sensor, f0, jo);
  auto t0 = Clock::now();
  for (int d = 1; d <= max_degree; ++d) {
    for (auto& p : solver.stars_) p.used = true;
    solver.Fit(d, d >= min_degree ? base.outlier_rounds : 0);
    if (d < min_degree) continue;
    if (base.refraction.estimate && d == min_degree) solver.FitRefraction(base.outlier_rounds);
    CalibrationResult cal;
    solver.Finish(&cal);
    CandidateScore c;
    c.model = {d, base.sigma_floor_px, base.pixel_phase_harmonics, base.refraction.estimate};
    const double n = cal.fit.residuals, p = cal.fit.parameters;
    const double chi2 = cal.fit.unit_weight_sigma * cal.fit.unit_weight_sigma * (n - p);
    c.parameters = cal.fit.parameters;
    c.fit_rms_px = cal.fit.residual_rms_um / sensor.pixel_pitch_um;
    c.ok = n > p && std::isfinite(chi2) && chi2 > 0;
    c.reason = c.ok ? "" : fmt::format("{} residuals for {} parameters", n, p);
    c.score = c.ok ? n * std::log(chi2 / n) + p * std::log(n) : NAN;
    c.seconds = SecondsSince(t0);
    t0 = Clock::now();
    out.push_back(c);
  }
  return out;
}

// Index of the simplest candidate (first in `order`) within the tolerance of the best score.
int SimplestNearBest(const std::vector<CandidateScore>& c, const std::vector<int>& order, SelectionCriterion criterion,
                     const ModelSelectionOptions& o) {
  int best = -1;
  for (int i : order)
    if (c[i].ok && (best < 0 || c[i].score < c[best].score)) best = i;
  if (best < 0) return -1;
  for (int i : order) {
    if (!c[i].ok) continue;
    const bool near = criterion == SelectionCriterion::kCrossValidation
                          ? c[i].score <= c[best].score * (1.0 + o.min_relative_gain)
                          : c[i].score <= c[best].score + o.min_bic_drop;
    if (near) return i;
  }
  return best;
}

}  // namespace

std::string SelectionCriterionName(SelectionCriterion criterion) {
  return criterion == SelectionCriterion::kCrossValidation ? "cross_validation" : "information_criterion";
}

bool ModelSelectionOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = "model selection: " + m;
    return false;
  };
  if (min_degree < 1 || max_degree > camera::PolynomialDistortion::kMaxDegree || min_degree > max_degree)
    return fail(fmt::format("degrees must satisfy 1 <= min <= max <= {}", camera::PolynomialDistortion::kMaxDegree));
  if (folds < 2) return fail("folds must be >= 2");
  if (fold_max_iterations < 1) return fail("fold iterations must be >= 1");
  if (num_threads < 1) return fail("threads must be >= 1");
  if (!(continuation_function_tolerance > 0 && continuation_function_tolerance < 1))
    return fail("continuation function tolerance must be in (0, 1)");
  if (min_frames_for_cross_validation < 2) return fail("cross-validation needs at least 2 frames");
  if (!(min_relative_gain >= 0) || !(min_bic_drop >= 0)) return fail("gains must be >= 0");
  if (!(residuals_per_distortion_coordinate > 0)) return fail("residuals per coordinate must be > 0");
  if (!(std::isnan(field_fill) || (field_fill >= 0 && field_fill <= 1))) return fail("field fill must be in [0, 1]");
  if (max_degree_small_field < 1 || max_degree_tiny_field < 1) return fail("small-field degrees must be >= 1");
  if (!(fill_for_cubic <= fill_for_any_degree)) return fail("fill_for_cubic must be <= fill_for_any_degree");
  if (!(sigma_floor_candidate_px > 0) || pixel_phase_candidate_harmonics < 1) return fail("ground candidates must be > 0");
  if (!(heldout_outlier_sigma >= 0) || !(heldout_sigma_floor_px >= 0)) return fail("held-out fit options must be >= 0");
  return true;
}

ModelSelection SelectJointModel(const std::vector<CalibrationFrame>& frames, const camera::SensorGeometry& sensor,
                                double f0, const JointOptions& base_in, const ModelSelectionOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError(why);
  if (!base_in.IsValid(&why)) throw OptionsError("joint calibration: " + why);
  if (frames.empty()) throw SolveError("no identified frames to calibrate");
  const auto t0 = Clock::now();
  ModelSelection sel;
  sel.frames = static_cast<int>(frames.size());
  for (const auto& f : frames) sel.points += static_cast<int>(f.stars.size());
  // The ground models start off when they are to be chosen; else the caller's are kept.
  JointOptions base = base_in;
  if (o.ground_models) {
    base.refraction.estimate = false;
    base.pixel_phase_harmonics = 0;
    base.sigma_floor_px = 0.0;
  }
  // Observability: the principal point of one frame; the degree by the stars and the fill.
  if (sel.frames < o.min_frames_free_principal_point) {
    base.hold_principal_point = true;
    base.held_principal_point_mm = Eigen::Vector2d::Zero();
    sel.warnings.push_back(fmt::format(
        "principal point held at the sensor centre ({:.1f}, {:.1f}) px: {} frame(s) cannot separate it from the "
        "attitude and the distortion (its sigma is 0 by construction)",
        (sensor.width_px - 1) / 2.0, (sensor.height_px - 1) / 2.0, sel.frames));
  }
  sel.degree_cap = o.min_degree;
  for (int d = o.min_degree + 1; d <= o.max_degree; ++d)
    if (2.0 * sel.points >= o.residuals_per_distortion_coordinate * camera::GaugeFixedPolynomial(d, sensor).num_free())
      sel.degree_cap = d;
  const int star_cap = sel.degree_cap;
  const bool small_field = std::isfinite(o.field_fill) && o.field_fill < o.fill_for_any_degree;
  if (small_field) {
    const int fill_cap = o.field_fill < o.fill_for_cubic ? o.max_degree_tiny_field : o.max_degree_small_field;
    sel.degree_cap = std::min(sel.degree_cap, std::max(o.min_degree, fill_cap));
  }
  if (star_cap < o.max_degree)
    sel.warnings.push_back(fmt::format("distortion degree capped at {} by the stars: {} stars give {} residuals, "
                                       "{} per free distortion coordinate needed",
                                       star_cap, sel.points, 2 * sel.points, o.residuals_per_distortion_coordinate));
  if (small_field && sel.degree_cap < star_cap)
    sel.warnings.push_back(fmt::format("distortion degree capped at {} by the field fill K_f = {:.3f} < {:g}",
                                       sel.degree_cap, o.field_fill,
                                       o.field_fill < o.fill_for_cubic ? o.fill_for_cubic : o.fill_for_any_degree));
  if (sel.points < o.target_points)
    sel.warnings.push_back(fmt::format("missed target: {} identified stars, {} wanted", sel.points, o.target_points));
  if (std::isfinite(o.field_fill) && o.field_fill < o.target_field_fill)
    sel.warnings.push_back(fmt::format("missed target: field fill K_f = {:.3f}, {:g} wanted", o.field_fill,
                                       o.target_field_fill));
  const ModelCandidate plain{o.min_degree, base.sigma_floor_px, base.pixel_phase_harmonics, base.refraction.estimate};
  if (sel.frames < o.min_frames_for_cross_validation) {
    sel.criterion = SelectionCriterion::kInformationCriterion;
    sel.warnings.push_back(fmt::format("missed target: {} frame(s), {} wanted for cross-validation: degree chosen "
                                       "by BIC, ground models not estimated",
                                       sel.frames, o.min_frames_for_cross_validation));
    sel.candidates = InformationCriterionDegrees(frames, o.min_degree, sel.degree_cap, sensor, f0, base);
    std::vector<int> order(sel.candidates.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    sel.chosen_candidate = SimplestNearBest(sel.candidates, order, sel.criterion, o);
  } else {
    sel.criterion = SelectionCriterion::kCrossValidation;
    sel.folds = sel.frames <= o.leave_one_out_max_frames ? sel.frames : std::min(o.folds, sel.frames);
    const Folds folds = MakeFolds(frames, sel.folds);
    std::vector<double> uws(sel.degree_cap - o.min_degree + 1, NAN);
    internal::TaskPool pool(o.num_threads);
    sel.candidates = CrossValidateDegrees(frames, folds, plain, o.min_degree, sel.degree_cap, sensor, f0, base, o,
                                          pool, uws.data());
    std::vector<int> order(sel.candidates.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    sel.chosen_candidate = SimplestNearBest(sel.candidates, order, sel.criterion, o);
    // Ground models, each kept when it lowers the held-out RMS by the minimum gain; then the
    // neighbouring degrees again with them.
    const bool unmodelled = sel.chosen_candidate >= 0 && uws[sel.chosen_candidate] > o.ground_models_min_unit_weight_sigma;
    if (o.ground_models && unmodelled) {
      const auto try_candidate = [&](const ModelCandidate& m, bool simpler) {
        const CandidateScore c = CrossValidate(folds, m, sensor, f0, base, o, pool);
        sel.candidates.push_back(c);
        const CandidateScore& best = sel.candidates[sel.chosen_candidate];
        const double bound = best.score * (simpler ? 1.0 + o.min_relative_gain : 1.0 - o.min_relative_gain);
        if (c.ok && c.score < bound) sel.chosen_candidate = static_cast<int>(sel.candidates.size()) - 1;
      };
      ModelCandidate m = sel.candidates[sel.chosen_candidate].model;
      m.sigma_floor_px = o.sigma_floor_candidate_px;
      try_candidate(m, false);
      m = sel.candidates[sel.chosen_candidate].model;
      m.pixel_phase_harmonics = o.pixel_phase_candidate_harmonics;
      try_candidate(m, false);
      if (o.refraction_allowed) {
        m = sel.candidates[sel.chosen_candidate].model;
        m.refraction = true;
        try_candidate(m, false);
      }
      const ModelCandidate ground = sel.candidates[sel.chosen_candidate].model;
      if (ground.sigma_floor_px > 0 || ground.pixel_phase_harmonics > 0 || ground.refraction) {
        for (int step : {-1, +1}) {
          m = ground;
          m.distortion_degree += step;
          if (m.distortion_degree < o.min_degree || m.distortion_degree > sel.degree_cap) continue;
          try_candidate(m, step < 0);
        }
      }
    }
  }
  if (sel.chosen_candidate < 0) {
    std::string reasons;
    for (const auto& c : sel.candidates) reasons += "; " + Describe(c.model) + ": " + c.reason;
    throw SolveError("model selection: no candidate could be fitted" + reasons);
  }
  sel.chosen = WithModel(base_in, sel.candidates[sel.chosen_candidate].model);
  sel.chosen.hold_principal_point = base.hold_principal_point;
  sel.chosen.held_principal_point_mm = base.held_principal_point_mm;
  sel.seconds = SecondsSince(t0);
  return sel;
}

nlohmann::json ModelSelectionJson(const ModelSelection& s) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json cands = nlohmann::json::array();
  for (size_t i = 0; i < s.candidates.size(); ++i) {
    const CandidateScore& c = s.candidates[i];
    nlohmann::json j = {{"distortion_degree", c.model.distortion_degree},
                        {"sigma_floor_px", c.model.sigma_floor_px},
                        {"pixel_phase", c.model.pixel_phase_harmonics},
                        {"refraction", c.model.refraction ? "estimate" : "none"},
                        {"ok", c.ok},
                        {"score", num(c.score)},
                        {"seconds", c.seconds},
                        {"chosen", static_cast<int>(i) == s.chosen_candidate}};
    if (s.criterion == SelectionCriterion::kCrossValidation) {
      j["heldout_rms_px"] = num(c.score);
      j["heldout_stars"] = c.heldout_stars;
    } else {
      j["bic"] = num(c.score);
      j["fit_rms_px"] = num(c.fit_rms_px);
      j["parameters"] = c.parameters;
    }
    if (!c.ok) j["reason"] = c.reason;
    cands.push_back(j);
  }
  return {{"criterion", SelectionCriterionName(s.criterion)},
          {"folds", s.folds},
          {"frames", s.frames},
          {"points", s.points},
          {"degree_cap", s.degree_cap},
          {"principal_point_held", s.chosen.hold_principal_point},
          {"chosen", cands.empty() || s.chosen_candidate < 0 ? nlohmann::json(nullptr) : cands[s.chosen_candidate]},
          {"candidates", cands},
          {"warnings", s.warnings},
          {"seconds", s.seconds}};
}

std::vector<std::string> ModelSelectionLines(const ModelSelection& s) {
  std::vector<std::string> lines;
  const bool cv = s.criterion == SelectionCriterion::kCrossValidation;
  lines.push_back(cv ? fmt::format("model selection: {}-fold cross-validation over {} frames in {:.2f} s "
                                   "(held-out residual RMS per axis):",
                                   s.folds, s.frames, s.seconds)
                     : fmt::format("model selection: BIC over {} frame(s) in {:.2f} s:", s.frames, s.seconds));
  for (size_t i = 0; i < s.candidates.size(); ++i) {
    const CandidateScore& c = s.candidates[i];
    const std::string mark = static_cast<int>(i) == s.chosen_candidate ? " <- chosen" : "";
    if (!c.ok)
      lines.push_back(fmt::format("  {}: not scored ({})", Describe(c.model), c.reason));
    else if (cv)
      lines.push_back(fmt::format("  {}: {:.4f} px over {} stars{}", Describe(c.model), c.score, c.heldout_stars, mark));
    else
      lines.push_back(fmt::format("  {}: BIC {:.1f} (fit RMS {:.4f} px, {} parameters){}", Describe(c.model), c.score,
                                  c.fit_rms_px, c.parameters, mark));
  }
  return lines;
}

}  // namespace starcal::calibrate
