#pragma once
// The colour term of a calibration (calibration.json `colour_model`, fitted by
// analysis/colour_model.h): per spectral class c a correction field dD_c added to the calibrated
// distortion D for a star of that class,
//     u - u0 + D(u, v) + dD_c(u, v) = f X/Z          (SPEC eq. 1, sensor mm / um),
// dD_c a polynomial of (s, t) = (u, v) / R in PolynomialDistortion's monomial order. A star of
// unknown class keeps D alone (D is the calibration's mix of colours).
#include <map>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "starcal/camera/camera_model.h"

namespace starcal {

struct ColourTerm {
  bool in_model = false;      // false: type "none" (or absent): no colour dependence
  int degree = 0;             // of the correction fields
  double radius_mm = 0.0;     // normalisation radius R (must be the sensor's)
  struct Field {
    Eigen::VectorXd du_um, dv_um;  // dD_c coefficients (um) per axis
  };
  std::map<char, Field> classes;   // fitted classes: 'B', 'A', 'F', 'G', 'K', 'M', ...

  // The term of a `colour_model` block; absent / type "none": in_model false. Throws
  // InputError(source, "'colour_model.<key>' <problem>") for a malformed block.
  static ColourTerm FromJson(const nlohmann::json& block, const std::string& source);
  // The classes it holds, e.g. "AFGKM".
  std::string ClassNames() const;
  // The camera for stars of `spectral_class`: dD_c added to its distortion (a pinhole becomes a
  // polynomial of the term's degree). InputError(source, ...) when not in the model, the class
  // is not in it, or the camera cannot carry the term (Brown-Conrady, lower polynomial degree,
  // another normalisation radius).
  camera::CameraModel CameraFor(const camera::CameraModel& camera, char spectral_class,
                                const std::string& source) const;
};

}  // namespace starcal
