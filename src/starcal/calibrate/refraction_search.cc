#include "starcal/calibrate/refraction_search.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

namespace starcal::calibrate {

namespace {

constexpr double kRunnerUpSeparationRad = 20.0 * M_PI / 180.0;

struct Prepared {
  Eigen::Vector3d d;
  Eigen::Matrix<double, 2, 3> p;  // d(whitened residual)/d(direction)
};

class Evaluator {
 public:
  Evaluator(const std::vector<ZenithSearchStar>& stars, const Eigen::VectorXd& r, const Eigen::MatrixXd& j,
            double min_elevation_rad)
      : r_(r), min_cos_zenith_(std::sin(min_elevation_rad)) {
    for (const auto& s : stars) {
      Prepared p;
      p.d = s.direction_icrs;
      const Eigen::Vector3d v = s.cam_from_icrs * s.direction_icrs;
      const double iz = 1.0 / v.z(), x = v.x() * iz, y = v.y() * iz;
      Eigen::Matrix<double, 2, 3> dr_dv;
      dr_dv << iz, 0, -x * iz, 0, iz, -y * iz;
      p.p = (-s.focal_length_mm / s.sigma_mm) * dr_dv * s.cam_from_icrs;
      prepared_.push_back(p);
    }
    if (j.cols() > 0) {
      Eigen::HouseholderQR<Eigen::MatrixXd> qr(j);
      q_ = qr.householderQ() * Eigen::MatrixXd::Identity(j.rows(), j.cols());
      qtr_ = q_.transpose() * r_;
    }
    g_.resize(r_.size());
  }

  // Chi^2 drop and best A at zenith z; false if z is ruled out.
  bool Evaluate(const Eigen::Vector3d& z, double* drop, double* a) {
    for (size_t k = 0; k < prepared_.size(); ++k) {
      const double c = z.dot(prepared_[k].d);
      if (c < min_cos_zenith_) return false;
      g_.segment<2>(2 * k) = prepared_[k].p * ((z - c * prepared_[k].d) / c);
    }
    double gg = g_.squaredNorm(), gr = g_.dot(r_);
    if (q_.cols() > 0) {
      const Eigen::VectorXd qtg = q_.transpose() * g_;
      gg -= qtg.squaredNorm();
      gr -= qtg.dot(qtr_);
    }
    if (!(gg > 0)) return false;
    *a = -gr / gg;
    *drop = gr * gr / gg;
    return *a > 0;
  }

 private:
  std::vector<Prepared> prepared_;
  const Eigen::VectorXd& r_;
  Eigen::MatrixXd q_;
  Eigen::VectorXd qtr_, g_;
  double min_cos_zenith_;
};

}  // namespace

ZenithSearchResult SearchZenith(const std::vector<ZenithSearchStar>& stars, const Eigen::VectorXd& residual,
                                const Eigen::MatrixXd& other_jacobian, double min_elevation_rad, int points) {
  ZenithSearchResult best;
  if (stars.empty() || residual.size() != static_cast<Eigen::Index>(2 * stars.size())) return best;
  Evaluator ev(stars, residual, other_jacobian, min_elevation_rad);
  std::vector<std::pair<Eigen::Vector3d, double>> scored;
  // Fibonacci lattice: nearly uniform points on the sphere.
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < points; ++i) {
    const double zc = 1.0 - 2.0 * (i + 0.5) / points;
    const double rho = std::sqrt(std::max(0.0, 1.0 - zc * zc));
    const Eigen::Vector3d z(rho * std::cos(golden * i), rho * std::sin(golden * i), zc);
    double drop, a;
    if (!ev.Evaluate(z, &drop, &a)) continue;
    scored.push_back({z, drop});
    if (drop > best.chi2_drop) {
      best.found = true;
      best.zenith_icrs = z;
      best.a_rad = a;
      best.chi2_drop = drop;
    }
  }
  if (!best.found) return best;
  // Local refinement: grids of shrinking step around the best point (lattice spacing first).
  double step = std::sqrt(4.0 * M_PI / points);
  for (int level = 0; level < 4; ++level, step /= 4.0) {
    const Eigen::Vector3d c = best.zenith_icrs;
    const Eigen::Vector3d e1 = c.unitOrthogonal(), e2 = c.cross(e1);
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        const Eigen::Vector3d z = (c + step * 0.5 * (i * e1 + j * e2)).normalized();
        double drop, a;
        if (ev.Evaluate(z, &drop, &a) && drop > best.chi2_drop) {
          best.zenith_icrs = z;
          best.a_rad = a;
          best.chi2_drop = drop;
        }
      }
  }
  for (const auto& [z, drop] : scored)
    if (std::acos(std::clamp(z.dot(best.zenith_icrs), -1.0, 1.0)) > kRunnerUpSeparationRad)
      best.chi2_drop_runner_up = std::max(best.chi2_drop_runner_up, drop);
  return best;
}

}  // namespace starcal::calibrate
