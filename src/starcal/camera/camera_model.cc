#include "starcal/camera/camera_model.h"

#include <Eigen/LU>
#include <cmath>

#include "starcal/core/error.h"

namespace starcal::camera {

const char* DistortionKindName(DistortionKind kind) {
  switch (kind) {
    case DistortionKind::kNone:
      return "none";
    case DistortionKind::kPolynomial:
      return "polynomial";
    case DistortionKind::kBrownConrady:
      return "brown_conrady";
  }
  return "?";
}

bool DistortionKindFromName(const std::string& name, DistortionKind* kind) {
  for (DistortionKind k : {DistortionKind::kNone, DistortionKind::kPolynomial,
                           DistortionKind::kBrownConrady}) {
    if (name == DistortionKindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

CameraModel CameraModel::Pinhole(const SensorGeometry& sensor, double focal_length_mm,
                                 const Eigen::Vector2d& principal_point_mm) {
  CameraModel model;
  model.sensor = sensor;
  model.focal_length_mm = focal_length_mm;
  model.principal_point_mm = principal_point_mm;
  return model;
}

CameraModel CameraModel::Polynomial(const SensorGeometry& sensor, double focal_length_mm,
                                    const Eigen::Vector2d& principal_point_mm, int degree,
                                    const Eigen::VectorXd& full_coeffs_um) {
  PolynomialDistortion::CheckDegree(degree);
  const int n = PolynomialDistortion::NumTerms(degree);
  if (full_coeffs_um.size() != 2 * n) {
    throw OptionsError("polynomial camera of degree " + std::to_string(degree) + " needs " +
                       std::to_string(2 * n) + " coefficients, got " +
                       std::to_string(full_coeffs_um.size()));
  }
  CameraModel model = Pinhole(sensor, focal_length_mm, principal_point_mm);
  model.distortion_kind = DistortionKind::kPolynomial;
  model.polynomial_degree = degree;
  model.du_coeffs_um = full_coeffs_um.head(n);
  model.dv_coeffs_um = full_coeffs_um.tail(n);
  return model;
}

CameraModel CameraModel::BrownConrady(
    const SensorGeometry& sensor, double focal_length_mm,
    const Eigen::Vector2d& principal_point_mm,
    const std::array<double, BrownConradyDistortion::kNumParams>& params) {
  CameraModel model = Pinhole(sensor, focal_length_mm, principal_point_mm);
  model.distortion_kind = DistortionKind::kBrownConrady;
  model.brown_conrady_params = params;
  return model;
}

bool CameraModel::IsValid(std::string* error) const {
  std::string problem;
  if (!sensor.IsValid(&problem)) {
  } else if (!(focal_length_mm > 0.0) || !std::isfinite(focal_length_mm)) {
    problem = "focal length must be a positive number of mm";
  } else if (!principal_point_mm.allFinite()) {
    problem = "principal point is not finite";
  } else if (distortion_kind == DistortionKind::kPolynomial) {
    if (polynomial_degree < PolynomialDistortion::kMinDegree ||
        polynomial_degree > PolynomialDistortion::kMaxDegree) {
      problem = "polynomial degree " + std::to_string(polynomial_degree) + " outside [1, 8]";
    } else {
      const int n = PolynomialDistortion::NumTerms(polynomial_degree);
      if (du_coeffs_um.size() != n || dv_coeffs_um.size() != n) {
        problem = "polynomial of degree " + std::to_string(polynomial_degree) + " needs " +
                  std::to_string(n) + " coefficients per axis";
      } else if (!du_coeffs_um.allFinite() || !dv_coeffs_um.allFinite()) {
        problem = "polynomial coefficients are not finite";
      }
    }
  } else if (distortion_kind == DistortionKind::kBrownConrady) {
    for (double p : brown_conrady_params) {
      if (!std::isfinite(p)) problem = "Brown-Conrady parameters are not finite";
    }
  }
  if (problem.empty()) return true;
  if (error != nullptr) *error = problem;
  return false;
}

Eigen::Vector2d CameraModel::principal_point_px() const {
  return sensor.PixelFromSensorMm(principal_point_mm);
}

Eigen::VectorXd CameraModel::FullPolynomialCoeffsUm() const {
  if (distortion_kind != DistortionKind::kPolynomial) return Eigen::VectorXd();
  Eigen::VectorXd full(du_coeffs_um.size() + dv_coeffs_um.size());
  full << du_coeffs_um, dv_coeffs_um;
  return full;
}

Eigen::Vector2d CameraModel::DistortionMm(const Eigen::Vector2d& sensor_mm) const {
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  const double radius = sensor.NormalisationRadiusMm();
  switch (distortion_kind) {
    case DistortionKind::kNone:
      break;
    case DistortionKind::kPolynomial:
      PolynomialDistortion::Evaluate(polynomial_degree, du_coeffs_um.data(),
                                     dv_coeffs_um.data(), sensor_mm.x(), sensor_mm.y(), radius,
                                     &d.x(), &d.y());
      break;
    case DistortionKind::kBrownConrady:
      BrownConradyDistortion::Evaluate(brown_conrady_params.data(), sensor_mm.x(),
                                       sensor_mm.y(), radius, &d.x(), &d.y());
      break;
  }
  return d;
}

Eigen::Vector2d CameraModel::DistortionMm(const Eigen::Vector2d& sensor_mm,
                                          Eigen::Matrix2d* jacobian) const {
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  double jac[4] = {0.0, 0.0, 0.0, 0.0};
  const double radius = sensor.NormalisationRadiusMm();
  switch (distortion_kind) {
    case DistortionKind::kNone:
      break;
    case DistortionKind::kPolynomial:
      PolynomialDistortion::EvaluateWithJacobian(polynomial_degree, du_coeffs_um.data(),
                                                 dv_coeffs_um.data(), sensor_mm.x(),
                                                 sensor_mm.y(), radius, &d.x(), &d.y(), jac);
      break;
    case DistortionKind::kBrownConrady:
      BrownConradyDistortion::EvaluateWithJacobian(brown_conrady_params.data(), sensor_mm.x(),
                                                   sensor_mm.y(), radius, &d.x(), &d.y(), jac);
      break;
  }
  *jacobian << jac[0], jac[1], jac[2], jac[3];
  return d;
}

Eigen::Vector2d CameraModel::TangentPlaneMm(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d measured_mm = sensor.SensorMmFromPixel(px);
  return measured_mm + DistortionMm(measured_mm) - principal_point_mm;
}

Eigen::Vector3d CameraModel::DirectionFromPixel(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d tangent_mm = TangentPlaneMm(px);
  return Eigen::Vector3d(tangent_mm.x(), tangent_mm.y(), focal_length_mm).normalized();
}

std::optional<Eigen::Vector2d> CameraModel::PixelFromDirection(
    const Eigen::Vector3d& dir_cam) const {
  if (!(dir_cam.z() > 0.0) || !dir_cam.allFinite()) return std::nullopt;
  const Eigen::Vector2d target_mm =
      principal_point_mm + focal_length_mm * dir_cam.head<2>() / dir_cam.z();
  if (distortion_kind == DistortionKind::kNone) return sensor.PixelFromSensorMm(target_mm);

  // Newton on g(u) = u + D(u) - target; start from the first-order inverse.
  const double pitch_mm = sensor.pixel_pitch_mm();
  const double escape_mm = 10.0 * sensor.NormalisationRadiusMm() + target_mm.norm();
  Eigen::Vector2d u_mm = target_mm - DistortionMm(target_mm);
  constexpr int kMaxIterations = 50;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    Eigen::Matrix2d jacobian;
    const Eigen::Vector2d residual_mm = u_mm + DistortionMm(u_mm, &jacobian) - target_mm;
    jacobian += Eigen::Matrix2d::Identity();
    const double det = jacobian.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    const Eigen::Vector2d step_mm = jacobian.inverse() * residual_mm;
    u_mm -= step_mm;
    if (!u_mm.allFinite() || u_mm.norm() > escape_mm) return std::nullopt;
    // Quadratic convergence: once the step is below 1e-11 px the error is far below 1e-9 px.
    if (step_mm.norm() < 1e-11 * pitch_mm) return sensor.PixelFromSensorMm(u_mm);
  }
  // Accept a stalled iteration only if it meets the promised tolerance.
  const Eigen::Vector2d residual_mm = u_mm + DistortionMm(u_mm) - target_mm;
  if (residual_mm.norm() < 1e-9 * pitch_mm) return sensor.PixelFromSensorMm(u_mm);
  return std::nullopt;
}

}  // namespace starcal::camera
