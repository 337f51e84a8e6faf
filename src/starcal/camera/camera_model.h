#pragma once
// The runtime camera model of SPEC eq. 1 (Smetanin et al. 2017):
//     u - u0 + Du(u, v) = f X/Z,    v - v0 + Dv(u, v) = f Y/Z
// (u, v): MEASURED sensor position in mm from the sensor centre (sensor_geometry.h; for a
// flipped readout parity u runs along decreasing column, the one place parity enters);
// (u0, v0): principal point offset from the sensor centre (mm); f: focal length (mm);
// (X, Y, Z): direction in the camera frame (+Z boresight, +X along +u, i.e. increasing column
// for normal parity, decreasing column for flipped; +Y increasing row). D is the generalized
// distortion, a function of the measured position: the corrected position is measured + D, and
// corrected - principal point is the tangent-plane point f X/Z.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

#include "starcal/camera/brown_conrady.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/camera/sensor_geometry.h"

namespace starcal::camera {

// Which distortion a CameraModel carries.
enum class DistortionKind { kNone, kPolynomial, kBrownConrady };
// "none", "polynomial", "brown_conrady".
const char* DistortionKindName(DistortionKind kind);
// Parses a name written by DistortionKindName; false when unknown.
bool DistortionKindFromName(const std::string& name, DistortionKind* kind);

// A camera: sensor, pinhole intrinsics and distortion. Plain value type.
struct CameraModel {
  SensorGeometry sensor;
  double focal_length_mm = 0.0;
  // (u0, v0): principal point offset from the sensor centre, mm.
  Eigen::Vector2d principal_point_mm = Eigen::Vector2d::Zero();
  DistortionKind distortion_kind = DistortionKind::kNone;
  // Polynomial distortion (kPolynomial): degree and NumTerms(degree) coefficients per axis,
  // um, in PolynomialDistortion's monomial order.
  int polynomial_degree = PolynomialDistortion::kDefaultDegree;
  Eigen::VectorXd du_coeffs_um;
  Eigen::VectorXd dv_coeffs_um;
  // Brown-Conrady parameters (kBrownConrady): k1, k2, k3, p1, p2, dimensionless.
  std::array<double, BrownConradyDistortion::kNumParams> brown_conrady_params{};

  // A distortion-free camera.
  static CameraModel Pinhole(const SensorGeometry& sensor, double focal_length_mm,
                             const Eigen::Vector2d& principal_point_mm);
  // A polynomial camera from its full coefficient vector [du..., dv...] (um).
  static CameraModel Polynomial(const SensorGeometry& sensor, double focal_length_mm,
                                const Eigen::Vector2d& principal_point_mm, int degree,
                                const Eigen::VectorXd& full_coeffs_um);
  // A Brown-Conrady camera (params k1, k2, k3, p1, p2).
  static CameraModel BrownConrady(
      const SensorGeometry& sensor, double focal_length_mm,
      const Eigen::Vector2d& principal_point_mm,
      const std::array<double, BrownConradyDistortion::kNumParams>& params);

  // Checks sensor, f > 0, finite values, degree and coefficient counts; else fills *error.
  bool IsValid(std::string* error) const;

  // Principal point in pixel coordinates (x0, y0) = sensor.PixelFromSensorMm(u0, v0).
  Eigen::Vector2d principal_point_px() const;
  // Full polynomial coefficient vector [du..., dv...] (um); empty unless kPolynomial.
  Eigen::VectorXd FullPolynomialCoeffsUm() const;

  // Distortion D (mm) at a measured sensor position (mm from the centre).
  Eigen::Vector2d DistortionMm(const Eigen::Vector2d& sensor_mm) const;
  // Distortion D (mm) and its Jacobian dD/d(u, v) (dimensionless), analytic.
  Eigen::Vector2d DistortionMm(const Eigen::Vector2d& sensor_mm,
                               Eigen::Matrix2d* jacobian) const;
  // Corrected position minus principal point (mm) of a measured pixel: (f X/Z, f Y/Z).
  Eigen::Vector2d TangentPlaneMm(const Eigen::Vector2d& px) const;
  // Unit direction (camera frame) of a measured pixel position.
  Eigen::Vector3d DirectionFromPixel(const Eigen::Vector2d& px) const;
  // Pixel position where a direction (camera frame, any length) is measured: solves
  // u + D(u) = u0 + f X/Z by Newton with the analytic Jacobian of D to 1e-9 px. nullopt when
  // Z <= 0 (behind the camera) or Newton does not converge.
  std::optional<Eigen::Vector2d> PixelFromDirection(const Eigen::Vector3d& dir_cam) const;
};

}  // namespace starcal::camera
