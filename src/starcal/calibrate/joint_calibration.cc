#include "starcal/calibrate/joint_calibration.h"

#include "starcal/calibrate/internal/joint_solver.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <map>
#include <memory>

#include <fmt/format.h>

#include "starcal/calibrate/frame_fit.h"
#include "starcal/calibrate/internal/star_cost.h"
#include "starcal/calibrate/refraction_search.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/camera/gauge.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"

namespace starcal::calibrate {

bool JointOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (distortion_degree < 0 || distortion_degree > camera::PolynomialDistortion::kMaxDegree)
    return fail(fmt::format("distortion degree must be in [0, {}]", camera::PolynomialDistortion::kMaxDegree));
  if (loss != "huber" && loss != "cauchy" && loss != "none")
    return fail("loss must be huber, cauchy or none");
  if (!(loss_scale > 0)) return fail("loss scale must be positive");
  if (!(outlier_threshold > 1)) return fail("outlier threshold must be > 1 sigma");
  if (outlier_rounds < 0 || outlier_rounds > 20) return fail("outlier rounds must be in [0, 20]");
  if (!(default_sigma_um > 0)) return fail("default sigma must be positive");
  if (!(sigma_floor_px >= 0 && sigma_floor_px < 100)) return fail("sigma floor must be in [0, 100) px");
  if (pixel_phase_harmonics < 0 || pixel_phase_harmonics > 8) return fail("pixel-phase harmonics must be in [0, 8]");
  if (pixel_phase_harmonics > 0 && distortion_degree < 1)
    return fail("the pixel-phase correction needs a distortion degree >= 1");
  if (min_stars_per_frame < 3) return fail("min stars per frame must be >= 3");
  if (max_iterations < 1) return fail("max iterations must be >= 1");
  if (!(function_tolerance > 0 && function_tolerance < 1)) return fail("function tolerance must be in (0, 1)");
  if (num_threads < 1) return fail("threads must be >= 1");
  if (!held_principal_point_mm.allFinite()) return fail("held principal point must be finite");
  return refraction.IsValid(error);
}

CalibrationResult CalibrateJoint(const std::vector<CalibrationFrame>& frames,
                                 const camera::SensorGeometry& sensor,
                                 double nominal_focal_length_mm, const JointOptions& options) {
  return internal::CalibrateJointOn(internal::FrameRefsOf(frames), sensor, nominal_focal_length_mm, options);
}

CalibrationResult internal::CalibrateJointOn(const internal::FrameRefs& frames, const camera::SensorGeometry& sensor,
                                             double nominal_focal_length_mm, const JointOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("joint calibration: " + why);
  if (frames.empty()) throw SolveError("no identified frames to calibrate");
  const auto t0 = std::chrono::steady_clock::now();
  internal::JointSolver solver(frames, sensor, nominal_focal_length_mm, options);
  // The full model straight from the identification's attitudes (the problem is nearly
  // linear); then the "before correction" residuals of the best pinhole on the same stars.
  const bool trace = std::getenv("STARCAL_TRACE_SOLVER") != nullptr;
  auto lap = [&](const char* what) {
    if (trace)
      std::fprintf(stderr, "joint: %s done at %.2f s\n", what,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  };
  lap("setup");
  // Continuation through the odd degrees >= 3 below the target (where the radial part of a
  // lens' distortion lives): each started from the converged one below, with the first outlier
  // rejection of each degree decided at the converged degree below (FitFromLower).
  if (options.degree_continuation)
    for (int degree = 3; degree < options.distortion_degree; degree += 2) solver.FitFromLower(degree, 0);
  solver.FitFromLower(options.distortion_degree, options.outlier_rounds);
  lap("fit");
  if (options.refraction.estimate) {
    solver.FitRefraction(options.outlier_rounds);
    lap("refraction");
  }
  CalibrationResult result;
  result.method = "joint";
  solver.Finish(&result);
  if (solver.search_.found)
    result.details["refraction_search"] = {{"chi2_drop", solver.search_.chi2_drop},
                                           {"chi2_drop_runner_up_20deg", solver.search_.chi2_drop_runner_up}};
  lap("covariance and outputs");
  result.fit.residual_rms_uncorrected_um = solver.PinholeResidualsUm(&result.stars);
  lap("pinhole residuals");
  result.fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace starcal::calibrate
