#include "starcal/calibration/refraction.h"

#include <algorithm>
#include <cmath>

namespace starcal {
namespace {
constexpr double kMinCosZenith = 1e-3;  // below ~0.06 deg elevation the law is not applied
}  // namespace

bool RefractedDirection(const Eigen::Vector3d& d, const Eigen::Vector3d& z, double a, double b,
                        Eigen::Vector3d* refracted, Eigen::Matrix3d* d_dz, Eigen::Vector3d* d_da,
                        Eigen::Vector3d* d_db) {
  const double c = z.dot(d);
  if (c <= kMinCosZenith) {
    *refracted = d;
    if (d_dz) d_dz->setZero();
    if (d_da) d_da->setZero();
    if (d_db) d_db->setZero();
    return false;
  }
  const Eigen::Vector3d w = z - c * d;             // towards the zenith, length sin(zeta)
  const double tan2 = (1.0 - c * c) / (c * c);     // tan^2(zeta)
  const double k = (a + b * tan2) / c;
  *refracted = d + k * w;
  if (d_dz) {
    // k = A / c + B (1 / c^3 - 1 / c);  dc/dz = d^T;  dw/dz = I - d d^T.
    const double dk_dc = -a / (c * c) + b * (-3.0 / (c * c * c * c) + 1.0 / (c * c));
    *d_dz = k * (Eigen::Matrix3d::Identity() - d * d.transpose()) + dk_dc * w * d.transpose();
  }
  if (d_da) *d_da = w / c;
  if (d_db) *d_db = w * tan2 / c;
  return true;
}

Eigen::Vector3d RefractionEstimate::Apply(const Eigen::Vector3d& direction_icrs) const {
  if (!estimated) return direction_icrs;
  Eigen::Vector3d out;
  RefractedDirection(direction_icrs, zenith_icrs, a_rad, b_rad, &out);
  return out.normalized();
}

double RefractionEstimate::LiftRad(double elevation_rad) const {
  const double t = std::tan(M_PI / 2 - elevation_rad);
  return a_rad * t + b_rad * t * t * t;
}

double RefractionEstimate::ZenithRaDeg() const {
  const double ra = std::atan2(zenith_icrs.y(), zenith_icrs.x()) * 180.0 / M_PI;
  return ra < 0 ? ra + 360.0 : ra;
}

double RefractionEstimate::ZenithDecDeg() const {
  return std::asin(std::clamp(zenith_icrs.z() / zenith_icrs.norm(), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace starcal
