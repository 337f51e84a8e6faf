#pragma once
// Internal to the calibrate module: the solver behind CalibrateJoint (joint_calibration.h).
// One least-squares problem over all frames (solved in joint_solver_solve.cc): per-series intrinsics, one gauge-fixed distortion (plus the
// optional pixel-phase coefficients, pixel_phase.h) shared by all frames, one attitude per frame,
// and optionally one refraction law with its zenith (refraction_model.h).
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "starcal/calibrate/frame_fit.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/refraction_search.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/calibrate/internal/refracted_star_cost.h"
#include "starcal/calibrate/internal/star_cost.h"
#include "starcal/camera/gauge.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"

namespace starcal::calibrate::internal {

// Frames by address: a series, or a subset of it, without copies.
using FrameRefs = std::vector<const CalibrationFrame*>;
inline FrameRefs FrameRefsOf(const std::vector<CalibrationFrame>& frames) {
  FrameRefs refs;
  refs.reserve(frames.size());
  for (const auto& f : frames) refs.push_back(&f);
  return refs;
}

// CalibrateJoint (joint_calibration.h) on frames by address.
CalibrationResult CalibrateJointOn(const FrameRefs& frames, const camera::SensorGeometry& sensor,
                                   double nominal_focal_length_mm, const JointOptions& options);

// One star prepared for the solver.
constexpr double kStandardRefractionArcsec = 58.0;     // A at sea level, 15 C (start value)
constexpr double kMaxSearchJacobianEntries = 6e7;     // dense zenith-search Jacobian limit

// (24 bytes: the measured position is read from the frame, JointSolver::MeasuredMm.)
struct PreparedStar {
  int frame;
  int star;
  double sigma_mm;
  bool used = true;
};

class JointSolver {
 public:
  static constexpr int kMaxHarmonics = 8;                                           // JointOptions::IsValid
  static constexpr int kMaxFeatures =
      (camera::PolynomialDistortion::kMaxDegree + 1) * (camera::PolynomialDistortion::kMaxDegree + 2) / 2 + kMaxHarmonics;

  JointSolver(const std::vector<CalibrationFrame>& frames, const camera::SensorGeometry& sensor,
              double f0, const JointOptions& options)
      : JointSolver(FrameRefsOf(frames), sensor, f0, options) {}
  // The frames by address (a subset of a series without copying it: the cross-validation folds);
  // they must outlive the solver.
  JointSolver(const FrameRefs& frames, const camera::SensorGeometry& sensor, double f0, const JointOptions& options)
      : frames_(frames), sensor_(sensor), options_(options) {
    for (const CalibrationFrame* frp : frames) {
      const CalibrationFrame& fr = *frp;
      if (!series_index_.count(fr.series)) {
        const int k = static_cast<int>(series_names_.size());
        series_index_[fr.series] = options.intrinsics_per_series ? k : 0;
        if (options.intrinsics_per_series || series_names_.empty()) series_names_.push_back(fr.series);
        else series_names_[0] = "all";
      }
    }
    const Eigen::Vector2d pp0 = options.hold_principal_point ? options.held_principal_point_mm : Eigen::Vector2d::Zero();
    intrinsics_.assign(series_names_.size(), {pp0.x(), pp0.y(), f0});
    quats_.resize(frames.size());
    frame_used_.assign(frames.size(), true);
    for (size_t i = 0; i < frames.size(); ++i) {
      const Eigen::Quaterniond q = frames[i]->cam_from_icrs.normalized();
      quats_[i] = {q.w(), q.x(), q.y(), q.z()};
    }
    sigma_known_ = true;
    size_t total = 0;
    for (const CalibrationFrame* fr : frames) total += fr->stars.size();
    stars_.reserve(total);
    for (size_t i = 0; i < frames.size(); ++i)
      for (size_t j = 0; j < frames[i]->stars.size(); ++j) {
        const auto& o = frames[i]->stars[j];
        PreparedStar p;
        p.frame = static_cast<int>(i);
        p.star = static_cast<int>(j);
        p.sigma_mm = StarSigmaMm(o.sigma_px, sensor.pixel_pitch_um, options.sigma_floor_px, options.default_sigma_um);
        if (!(o.sigma_px > 0)) sigma_known_ = false;
        stars_.push_back(p);
      }
    frame_first_star_.assign(frames.size() + 1, 0);
    for (size_t i = 0; i < frames.size(); ++i) frame_first_star_[i + 1] = frame_first_star_[i] + frames[i]->stars.size();
    for (const CalibrationFrame* fr : frames) series_of_frame_.push_back(series_index_.at(fr->series));
    norm_radius_mm_ = sensor.NormalisationRadiusMm();
  }

  // Runs a fit at the given distortion degree (0 = pinhole) with outlier rounds; the free
  // coefficients start at `start_coeffs` when given (of this degree's size), else at 0.
  void Fit(int degree, int outlier_rounds, const std::vector<double>* start_coeffs = nullptr) {
    SetDegree(degree);
    if (start_coeffs && start_coeffs->size() == coeffs_.size()) coeffs_ = *start_coeffs;
    for (int round = 0; round <= outlier_rounds; ++round) {
      SolveOnce();
      if (round == outlier_rounds || !RejectOutliers()) break;
    }
  }

  // One step of a continuation in degree: every star is eligible again, those beyond the outlier
  // threshold at the converged solution of the current (lower) degree start rejected, then the
  // fit at `degree` with outlier rounds (which may bring them back). Deciding the first rejection
  // at the converged lower degree rather than after the first robust fit of the new degree with
  // every star in it matters: on the real tetra3 frames that fit (Huber, ~7 % outliers) is pulled
  // to a principal point ~28 px off, and a rejection decided there locks in an inlier set whose
  // minimum stays there (docs/calibration.md, "Continuation in degree").
  void FitFromLower(int degree, int outlier_rounds) {
    for (auto& p : stars_) p.used = true;
    if (solved_) RejectOutliers();
    Fit(degree, outlier_rounds);
  }

  int degree() const { return degree_; }

  // The unit-weight sigma sqrt(chi2 / (residuals - parameters)) of the current solution, as
  // Finish computes it (NaN without redundancy), without the covariance.
  double UnitWeightSigma() const {
    RefreshMappedCoefficients();
    double chi2 = 0;
    int nobs = 0;
    for (size_t k = 0; k < stars_.size(); ++k) {
      if (!stars_[k].used || !frame_used_[stars_[k].frame]) continue;
      chi2 += ResidualMm(k).squaredNorm() / (stars_[k].sigma_mm * stars_[k].sigma_mm);
      ++nobs;
    }
    const int ns = static_cast<int>(intrinsics_.size());
    const int nr = refraction_active_ ? (options_.refraction.fit_b ? 4 : 3) : 0;
    int params = 3 * ns + (degree_ > 0 ? num_free_ : 0) + nr - (options_.hold_principal_point ? 2 * ns : 0);
    for (size_t i = 0; i < frames_.size(); ++i) params += frame_used_[i] ? 3 : 0;
    return 2 * nobs > params ? std::sqrt(chi2 / (2 * nobs - params)) : NAN;
  }

  // Switches the refraction estimate on from the options' start or a search of the sphere around
  // the current (refraction-free) solution; then refits with outlier rounds. Throws SolveError
  // when no zenith above every star's horizon explains the residuals.
  void FitRefraction(int outlier_rounds) {
    const RefractionFitOptions& ro = options_.refraction;
    Eigen::Vector3d z = ro.zenith_start_icrs;
    double a = ro.a_start_arcsec * kArcsecToRad;
    if (z.norm() == 0) {
      const ZenithSearchResult found = SearchForZenith();
      if (!found.found) throw SolveError("refraction: no zenith above every star's horizon fits the residuals");
      z = found.zenith_icrs;
      if (a == 0) a = found.a_rad;
      search_ = found;
    } else if (a == 0) {
      a = kStandardRefractionArcsec * kArcsecToRad;
    }
    zenith_ = {z.x(), z.y(), z.z()};
    refraction_ab_ = {a, ro.b_start_arcsec * kArcsecToRad};
    refraction_active_ = true;
    UpdateRefracted();
    for (int round = 0; round <= outlier_rounds; ++round) {
      SolveOnce();
      if (round == outlier_rounds || !RejectOutliers()) break;
    }
  }

  // The current refraction estimate (estimated = false when off); sigmas are set by Finish.
  RefractionEstimate Refraction() const {
    RefractionEstimate e;
    if (!refraction_active_) return e;
    e.estimated = true;
    e.zenith_icrs = Eigen::Vector3d(zenith_[0], zenith_[1], zenith_[2]).normalized();
    e.a_rad = refraction_ab_[0];
    e.b_rad = refraction_ab_[1];
    return e;
  }
  std::vector<std::array<double, 3>>& intrinsics() { return intrinsics_; }
  const std::vector<double>& coeffs() const { return coeffs_; }
  // Sets frame i's attitude (a start other than its cam_from_icrs).
  void SetAttitude(size_t i, const Eigen::Quaterniond& q) {
    const Eigen::Quaterniond u = q.normalized();
    quats_[i] = {u.w(), u.x(), u.y(), u.z()};
  }
  // The current attitude of frame i.
  Eigen::Quaterniond Attitude(size_t i) const {
    return Eigen::Quaterniond(quats_[i][0], quats_[i][1], quats_[i][2], quats_[i][3]).normalized();
  }

  // The measured position of star k in sensor mm (from the centre), from its frame.
  Eigen::Vector2d MeasuredMm(size_t k) const {
    const auto& p = stars_[k];
    return sensor_.SensorMmFromPixel(frames_[p.frame]->stars[p.star].measured_px);
  }

  // Unwhitened residual (mm) of star k at the current solution (RefreshMappedCoefficients first).
  Eigen::Vector2d ResidualMm(size_t k) const {
    const auto& p = stars_[k];
    double fx[kMaxFeatures], fy[kMaxFeatures];
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 3> unused_rotation, unused_intrinsics;
    StarCost::LinearizeStar(MeasuredMm(k), Direction(k), 1.0, quats_[p.frame].data(),
                            intrinsics_[series_of_frame_[p.frame]].data(), DistortionMm(k, fx, fy), &r,
                            &unused_rotation, &unused_intrinsics);
    return r;
  }

  void Finish(CalibrationResult* result);
  // The current camera of each series, refraction and pixel-phase estimate only (no covariance,
  // no per-star outputs): what a fixed-camera attitude fit needs.
  void FinishCameras(CalibrationResult* result) const;

  // Residuals (um) of every star with the best pinhole model (no distortion): per-series
  // x0, y0, f and per-frame attitudes, alternating per-frame attitude fits and a linear fit
  // of x0, y0, f, started from the current solution; written to stars[k].residual_uncorrected_um
  // (one StarSolution per solver star, Finish's order), left NaN for stars of unused frames.
  // Returns their RMS per axis over the used stars (um).
  double PinholeResidualsUm(std::vector<StarSolution>* stars) const;  // joint_solver_finish.cc

  // The reduced normal equations of the camera at a fixed camera (shards.h; joint_solver_shard.cc):
  // sets the degree, intrinsics [u0, v0, f] (mm) of every series and the free coefficients;
  // fits every frame's attitude with the camera held (Gauss-Newton with the options' robust
  // loss, outlier rounds as Fit's), then eliminates the attitudes:
  //   information = sum_i (C_i - B_i^T A_i^-1 B_i),  gradient = sum_i (g_p,i - B_i^T A_i^-1 g_i),
  // the sums of Accumulate's blocks over the used frames (the robust weights; cost = 1/2 sum rho).
  // *chi2 is sum |r|^2 of the used stars at unit weights.
  void ReduceAtCamera(int degree, const std::array<double, 3>& intrinsics, const std::vector<double>& coeffs,
                      Eigen::MatrixXd* information, Eigen::VectorXd* gradient, double* cost, double* chi2);
  bool sigma_known() const { return sigma_known_; }

  std::vector<PreparedStar> stars_;  // in frame order: frame i's stars are [frame_first_star_[i], [i + 1])
  std::vector<bool> frame_used_;
  int iterations_ = 0;
  ZenithSearchResult search_;  // the zenith search, when FitRefraction ran one

 private:
  void SetDegree(int degree) {
    degree_ = degree;
    gauge_.reset();
    num_free_ = num_dist_ = num_terms_ = num_harmonics_ = 0;
    coeffs_.assign(1, 0.0);
    feature_map_x_.resize(0, 0);
    feature_map_y_.resize(0, 0);
    mapped_for_.clear();
    if (degree == 0) return;
    gauge_ = std::make_unique<camera::GaugeFixedPolynomial>(degree, sensor_);
    num_dist_ = gauge_->num_free();
    num_terms_ = gauge_->num_terms();
    // The pixel-phase coefficients (px) follow the distortion's: their rows are the phase basis
    // in um (pitch x sin(2 pi k phi)), x row then y row.
    num_harmonics_ = options_.pixel_phase_harmonics;
    num_free_ = num_dist_ + 2 * num_harmonics_;
    coeffs_.assign(num_free_, 0.0);
    // A star's distortion rows are (fx^T Px, fy^T Py) with its features f = [monomials at the
    // measured (s, t); phase basis of its pixel x (resp. y)] (StarFeatures): Px, Py hold the
    // gauge's full_from_free (um per unit of c) and the phase columns. The correction is in pixel
    // axes; u runs along -x for a flipped readout (ColumnSign).
    const int nf = num_terms_ + num_harmonics_;
    feature_map_x_ = Eigen::MatrixXd::Zero(nf, num_free_);
    feature_map_y_ = Eigen::MatrixXd::Zero(nf, num_free_);
    feature_map_x_.topLeftCorner(num_terms_, num_dist_) = gauge_->full_from_free().topRows(num_terms_);
    feature_map_y_.topLeftCorner(num_terms_, num_dist_) = gauge_->full_from_free().bottomRows(num_terms_);
    for (int h = 0; h < num_harmonics_; ++h) {
      feature_map_x_(num_terms_ + h, num_dist_ + h) = sensor_.pixel_pitch_um * sensor_.ColumnSign();
      feature_map_y_(num_terms_ + h, num_dist_ + num_harmonics_ + h) = sensor_.pixel_pitch_um;
    }
  }

  // The features of star k (see SetDegree), num_terms_ + num_harmonics_ values each.
  void StarFeatures(size_t k, double* fx, double* fy) const {
    const auto& p = stars_[k];
    const Eigen::Vector2d& px = frames_[p.frame]->stars[p.star].measured_px;
    const Eigen::Vector2d mm = sensor_.SensorMmFromPixel(px);
    camera::PolynomialDistortion::BasisValues(degree_, mm.x() / norm_radius_mm_, mm.y() / norm_radius_mm_, fx);
    std::copy(fx, fx + num_terms_, fy);
    if (!num_harmonics_) return;
    double basis[kMaxHarmonics + 1];
    PixelPhaseCorrection::Basis(px.x(), num_harmonics_, basis);
    std::copy(basis, basis + num_harmonics_, fx + num_terms_);
    PixelPhaseCorrection::Basis(px.y(), num_harmonics_, basis);
    std::copy(basis, basis + num_harmonics_, fy + num_terms_);
  }

  // Distortion (mm) of star k at the current coefficients; its features are left in fx, fy.
  // RefreshMappedCoefficients first (once per loop over the stars, not per star).
  Eigen::Vector2d DistortionMm(size_t k, double* fx, double* fy) const {
    if (degree_ == 0) return Eigen::Vector2d::Zero();
    StarFeatures(k, fx, fy);
    const int nf = num_terms_ + num_harmonics_;
    return Eigen::Vector2d(Eigen::Map<const Eigen::VectorXd>(fx, nf).dot(mapped_x_),
                           Eigen::Map<const Eigen::VectorXd>(fy, nf).dot(mapped_y_)) * 1e-3;
  }

  // Px c and Py c for the current coefficients (cached; not thread-safe: call before threads).
  void RefreshMappedCoefficients() const {
    if (degree_ == 0 || mapped_for_ == coeffs_) return;
    const Eigen::Map<const Eigen::VectorXd> c(coeffs_.data(), num_free_);
    mapped_x_ = feature_map_x_ * c;
    mapped_y_ = feature_map_y_ * c;
    mapped_for_ = coeffs_;
  }

  // The distortion rows (2 x num_free_, row-major: x row, y row) from a star's features.
  void RowsFromFeatures(const double* fx, const double* fy, double* rows) const {
    const int nf = num_terms_ + num_harmonics_;
    Eigen::Map<Eigen::VectorXd>(rows, num_free_).noalias() =
        feature_map_x_.transpose() * Eigen::Map<const Eigen::VectorXd>(fx, nf);
    Eigen::Map<Eigen::VectorXd>(rows + num_free_, num_free_).noalias() =
        feature_map_y_.transpose() * Eigen::Map<const Eigen::VectorXd>(fy, nf);
  }

  // Star k's direction at the current refraction estimate (ICRS axes).
  const Eigen::Vector3d& Direction(size_t k) const { return refraction_active_ ? refracted_[k] : CatalogueDirection(k); }
  // Star k's unrefracted (geocentric apparent) direction, ICRS axes: its frame's, not copied.
  const Eigen::Vector3d& CatalogueDirection(size_t k) const {
    return frames_[stars_[k].frame]->stars[stars_[k].star].direction_icrs;
  }

  // Columns of the shared camera parameters in the solver's tangent space (joint_solver_solve.cc):
  // per series [u0, v0, f] (3 each), the free coefficients (nc: distortion, then pixel phase),
  // then, with refraction, the zenith's two tangent axes e1, e2, A and (when fitted) B (nr).
  struct CameraColumns {
    int ns = 0, nc = 0, nr = 0, np = 0;
    Eigen::Vector3d zenith_e1 = Eigen::Vector3d::UnitX(), zenith_e2 = Eigen::Vector3d::UnitY();
    int coeffs() const { return 3 * ns; }
    int refraction() const { return 3 * ns + nc; }
  };
  CameraColumns Columns() const;

  // Star k linearised at the current solution, whitened: residual r, its Jacobian with respect
  // to a small rotation of its frame's camera (2 x 3), to its series' [u0, v0, f] (2 x 3), to
  // the coefficients ((fx^T Px, fy^T Py) times row_scale, see SetDegree) and to the refraction
  // columns (first nr columns of j_refraction). RefreshMappedCoefficients first.
  struct StarLinearization {
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 3> j_rotation, j_intrinsics;
    Eigen::Matrix<double, 2, 4> j_refraction = Eigen::Matrix<double, 2, 4>::Zero();
    double fx[kMaxFeatures], fy[kMaxFeatures];  // features (StarFeatures) when a degree is set
    double row_scale = 0;                       // 1e-3 / sigma (StarCost::DistortionRowScale)
    int series = 0;
  };
  void Linearize(size_t k, const CameraColumns& columns, StarLinearization* out) const;

  // Normal equations of the current solution in the tangent space (joint_solver_solve.cc), the
  // stars weighted by the robust loss (w = rho'(|r|^2); `loss_kind` 0 = none, 1 = Huber,
  // 2 = Cauchy, `loss_scale` in sigma units): per frame A_i (3 x 3), B_i (rows 3 i .. of b,
  // 3 x P) and g_i; over all frames C (P x P) and g (P); cost = 1/2 sum rho.
  struct NormalEquations {
    std::vector<Eigen::Matrix3d> a;
    Eigen::MatrixXd b;
    Eigen::VectorXd g_frame;
    Eigen::MatrixXd c;
    Eigen::VectorXd g;
    double cost = 0;
  };
  // The used stars' feature Gram matrices sum s^2 f f^T (x and y), s = 1e-3 / sigma: the
  // coefficient block of C at unit weights is Px^T Gx Px + Py^T Gy Py.
  struct FeatureGram {
    Eigen::MatrixXd x, y;
  };
  FeatureGram UsedFeatureGram() const;
  void Accumulate(int loss_kind, double loss_scale, const FeatureGram& gram, NormalEquations* ne) const;
  // The options' loss as Accumulate's loss_kind.
  int LossKind() const { return options_.loss == "huber" ? 1 : options_.loss == "cauchy" ? 2 : 0; }
  // Marks the frames with at least min_stars_per_frame used stars as used; throws SolveError when none.
  void MarkUsedFrames();
  // Gauss-Newton on every used frame's attitude with the camera held (ReduceAtCamera).
  void FitAttitudesAtFixedCamera();

  // One robust least-squares solve of the current problem (joint_solver_solve.cc): a
  // Levenberg-Marquardt on the reduced camera system, the attitudes eliminated frame by frame.
  void SolveOnce();

  // The refracted direction of every star at the current refraction estimate.
  void UpdateRefracted() {
    if (!refraction_active_) return;
    const RefractionEstimate est = Refraction();
    refracted_.resize(stars_.size());
    for (size_t k = 0; k < stars_.size(); ++k) refracted_[k] = est.Apply(CatalogueDirection(k));
  }

  // Marks stars beyond the threshold (robust sigma of whitened residuals) as unused; true if
  // anything changed.
  bool RejectOutliers() {
    RefreshMappedCoefficients();
    std::vector<double> norms;
    std::vector<double> all(stars_.size(), 0.0);
    for (size_t k = 0; k < stars_.size(); ++k) {
      if (!frame_used_[stars_[k].frame]) continue;
      const double n = ResidualMm(k).norm() / stars_[k].sigma_mm;
      all[k] = n;
      if (stars_[k].used) norms.push_back(n);
    }
    if (norms.size() < 10) return false;
    const double sigma = RobustSigmaFromNorms(std::move(norms));
    bool changed = false;
    for (size_t k = 0; k < stars_.size(); ++k) {
      if (!frame_used_[stars_[k].frame]) continue;
      const bool keep = all[k] <= options_.outlier_threshold * sigma;
      if (keep != stars_[k].used) {
        stars_[k].used = keep;
        changed = true;
      }
    }
    return changed;
  }

  FrameRefs frames_;
  std::vector<size_t> frame_first_star_;  // per frame, and one past the last
  camera::SensorGeometry sensor_;
  JointOptions options_;
  std::map<std::string, int> series_index_;
  std::vector<std::string> series_names_;
  std::vector<std::array<double, 3>> intrinsics_;
  std::vector<std::array<double, 4>> quats_;
  std::vector<double> coeffs_;
  std::vector<int> series_of_frame_;  // per frame: index into intrinsics_
  std::unique_ptr<camera::GaugeFixedPolynomial> gauge_;
  int degree_ = 0;
  int num_free_ = 0;  // distortion (num_dist_) + pixel-phase coefficients
  int num_dist_ = 0;  // free distortion coordinates
  int num_terms_ = 0;       // monomials per axis at the current degree
  int num_harmonics_ = 0;   // pixel-phase harmonics per axis
  Eigen::MatrixXd feature_map_x_, feature_map_y_;  // Px, Py (SetDegree)
  mutable Eigen::VectorXd mapped_x_, mapped_y_;    // Px c, Py c for c = mapped_for_
  mutable std::vector<double> mapped_for_;
  double norm_radius_mm_ = 1.0;
  bool sigma_known_ = true;
  std::vector<Eigen::Vector3d> refracted_;   // per star: direction at the current refraction (when active)
  bool refraction_active_ = false;
  bool solved_ = false;  // a solve has run: the current solution is a converged fit
  std::array<double, 3> zenith_ = {0, 0, 1};      // unit vector, ICRS axes
  std::array<double, 2> refraction_ab_ = {0, 0};  // A, B (rad)

  // The linearised problem around the current solution and the zenith search on it.
  ZenithSearchResult SearchForZenith() const;  // joint_normal_equations.cc
};

}  // namespace starcal::calibrate::internal
