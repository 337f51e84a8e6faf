// The joint fit over shards of frames (shards.h); the reduction itself is
// JointSolver::ReduceAtCamera (joint_solver_shard.cc).
#include "starcal/calibrate/shards.h"

#include <Eigen/Cholesky>
#include <cmath>

#include <fmt/format.h>

#include "starcal/calibrate/internal/joint_solver.h"
#include "starcal/camera/gauge.h"
#include "starcal/core/error.h"

namespace starcal::calibrate {

namespace {
constexpr int kMaxStepHalvings = 8;

int NumFreeCoefficients(int degree, const camera::SensorGeometry& sensor) {
  return degree > 0 ? camera::GaugeFixedPolynomial(degree, sensor).num_free() : 0;
}
}  // namespace

ShardCamera ShardCamera::FromResult(const CalibrationResult& result) {
  if (result.method != "joint") throw OptionsError("shard camera: needs a joint calibration, not " + result.method);
  if (result.series.size() > 1) throw OptionsError("shard camera: the calibration has several series' intrinsics");
  if (result.refraction.estimated || result.pixel_phase.estimated)
    throw OptionsError("shard camera: refraction and pixel-phase estimates are not supported in shards");
  ShardCamera c;
  c.distortion_degree =
      result.camera.distortion_kind == camera::DistortionKind::kPolynomial ? result.camera.polynomial_degree : 0;
  c.parameters = result.parameters;
  const int expected = 3 + NumFreeCoefficients(c.distortion_degree, result.camera.sensor);
  if (c.parameters.size() != expected)
    throw OptionsError(fmt::format("shard camera: {} parameters for degree {}, expected {}", c.parameters.size(),
                                   c.distortion_degree, expected));
  return c;
}

ShardCamera ShardCamera::Start(int degree, double focal_length_mm, const camera::SensorGeometry& sensor) {
  ShardCamera c;
  c.distortion_degree = degree;
  c.parameters = Eigen::VectorXd::Zero(3 + NumFreeCoefficients(degree, sensor));
  c.parameters[2] = focal_length_mm;
  return c;
}

ShardReduction& ShardReduction::operator+=(const ShardReduction& o) {
  if (information.size() == 0) {
    *this = o;
    return *this;
  }
  if (o.information.size() == 0) return *this;
  if (o.distortion_degree != distortion_degree || o.gradient.size() != gradient.size())
    throw OptionsError(fmt::format("shard reductions of degree {} and {} cannot be added", distortion_degree,
                                   o.distortion_degree));
  information += o.information;
  gradient += o.gradient;
  cost += o.cost;
  chi2 += o.chi2;
  frames += o.frames;
  frames_used += o.frames_used;
  observations += o.observations;
  rejected += o.rejected;
  sigma_known = sigma_known && o.sigma_known;
  return *this;
}

bool ShardOptionsAreValid(const JointOptions& options, std::string* error) {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!options.IsValid(error)) return false;
  if (options.intrinsics_per_series) return fail("shards fit one camera: intrinsics_per_series must be off");
  if (options.refraction.estimate) return fail("shards do not estimate refraction");
  if (options.pixel_phase_harmonics > 0) return fail("shards do not estimate the pixel-phase correction");
  if (options.hold_principal_point) return fail("shards do not hold the principal point");
  return true;
}

ShardReduction ReduceShard(const std::vector<CalibrationFrame>& frames, const camera::SensorGeometry& sensor,
                           const ShardCamera& at, const JointOptions& options) {
  std::string why;
  if (!ShardOptionsAreValid(options, &why)) throw OptionsError("shard: " + why);
  if (at.parameters.size() < 3 || !at.parameters.allFinite() || !(at.parameters[2] > 0))
    throw OptionsError("shard camera: needs finite [u0, v0, f > 0, coefficients..]");
  if (frames.empty()) throw SolveError("shard: no identified frames");
  internal::JointSolver solver(frames, sensor, at.parameters[2], options);
  const std::vector<double> coeffs(at.parameters.data() + 3, at.parameters.data() + at.parameters.size());
  ShardReduction r;
  r.distortion_degree = at.distortion_degree;
  solver.ReduceAtCamera(at.distortion_degree, {at.parameters[0], at.parameters[1], at.parameters[2]}, coeffs,
                        &r.information, &r.gradient, &r.cost, &r.chi2);
  r.frames = static_cast<int>(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) r.frames_used += solver.frame_used_[i] ? 1 : 0;
  for (const auto& p : solver.stars_) {
    if (!solver.frame_used_[p.frame]) continue;
    if (p.used) ++r.observations;
    else ++r.rejected;
  }
  r.sigma_known = solver.sigma_known();
  return r;
}

ShardCamera StepShardCamera(const ShardCamera& at, const ShardReduction& total) {
  if (total.information.rows() != at.parameters.size() || total.distortion_degree != at.distortion_degree)
    throw OptionsError("shard step: the reduction does not belong to this camera's degree");
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(total.information);
  const Eigen::VectorXd dp = ldlt.solve(-total.gradient);
  if (ldlt.info() != Eigen::Success || !dp.allFinite() || !(ldlt.vectorD().minCoeff() > 0))
    throw SolveError(fmt::format("shard step: the camera's {} parameters are not determined by {} stars in {} frames",
                                 at.parameters.size(), total.observations, total.frames_used));
  ShardCamera next = at;
  next.parameters += dp;
  return next;
}

Eigen::MatrixXd ShardCovariance(const ShardReduction& total) {
  const int p = static_cast<int>(total.information.rows());
  Eigen::MatrixXd cov = total.information.ldlt().solve(Eigen::MatrixXd::Identity(p, p));
  if (!total.sigma_known) {
    const int dof = 2 * total.observations - 3 * total.frames_used - p;
    cov *= dof > 0 ? total.chi2 / dof : NAN;
  }
  return cov;
}

ShardFitSummary FitShards(int num_shards, const std::function<ShardReduction(int, const ShardCamera&)>& reduce,
                          const ShardCamera& start, int max_iterations, double step_tolerance_sigma) {
  if (num_shards < 1) throw OptionsError("shards: at least one shard");
  if (max_iterations < 1) throw OptionsError("shards: max iterations must be >= 1");
  auto reduce_all = [&](const ShardCamera& at) {
    ShardReduction sum;
    for (int s = 0; s < num_shards; ++s) sum += reduce(s, at);
    return sum;
  };
  ShardFitSummary out;
  out.camera = start;
  out.reduction = reduce_all(start);
  out.cost.push_back(out.reduction.cost);
  for (out.iterations = 1; out.iterations <= max_iterations; ++out.iterations) {
    const ShardCamera full_step = StepShardCamera(out.camera, out.reduction);
    const Eigen::VectorXd dp = full_step.parameters - out.camera.parameters;
    const Eigen::VectorXd sigma = ShardCovariance(out.reduction).diagonal().cwiseMax(0).cwiseSqrt();
    ShardCamera trial = full_step;
    ShardReduction at_trial = reduce_all(trial);
    out.cost.push_back(at_trial.cost);
    for (int h = 0; h < kMaxStepHalvings && !(at_trial.cost <= out.reduction.cost); ++h) {
      trial.parameters = out.camera.parameters + dp * std::ldexp(1.0, -(h + 1));
      at_trial = reduce_all(trial);
      out.cost.push_back(at_trial.cost);
    }
    const bool small = ((trial.parameters - out.camera.parameters).array().abs() <=
                        step_tolerance_sigma * sigma.array())
                           .all();
    out.camera = trial;
    out.reduction = at_trial;
    if (small) {
      out.converged = true;
      break;
    }
  }
  out.iterations = std::min(out.iterations, max_iterations);
  out.covariance = ShardCovariance(out.reduction);
  return out;
}

}  // namespace starcal::calibrate
