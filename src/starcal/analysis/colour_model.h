#pragma once
// Colour-dependent term of the camera model (issue #5: lateral colour; chromatic refraction on
// the ground when it is not modelled in the apparent places). Built on the per-spectral-class
// residual fields of AnalyseSpectralClasses (distortion_maps.h):
//  - a significance test of "one residual field for all classes" against "one field per class";
//  - per class, the correction dD_c = -(field_c - field_mean) (um) that is added to the
//    calibrated distortion D for a star of that class, so that
//        u - u0 + D(u, v) + dD_c(u, v) = f X/Z      (SPEC eq. 1, sensor mm / um)
//    The calibrated D is the one of the calibration's mix of star colours: a star of unknown
//    class keeps D alone;
//  - the `colour_model` block of calibration.json (applied by calibration/colour_term.h:
//    `starcal map --spectral-class`, starcal::Calibration).
#include <Eigen/Core>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/analysis/distortion_maps.h"
#include "starcal/camera/camera_model.h"

namespace starcal::analysis {

// Upper tail P(chi^2 > x) of the chi-square distribution with `dof` degrees of freedom, i.e.
// the regularized upper incomplete gamma function Q(dof / 2, x / 2). 1 for x <= 0.
double ChiSquareSurvival(double x, int dof);

// Likelihood-ratio test of per-class residual fields against one common field, over the stars
// of the classes that were fitted: with k classes, m terms per axis and n stars,
//   chi2 = (RSS_common - sum_c RSS_c) / sigma^2,  sigma^2 = sum_c RSS_c / (2 n - 2 k m),
//   dof = 2 (k - 1) m.
// RSS_common is computed exactly from the class fits (pooled normal equations), without a refit.
// Residuals are treated as independent (a star seen in many frames with a catalogue error
// repeats its error: real data make the test somewhat optimistic).
struct ColourTest {
  bool ok = false;
  std::string reason;            // why the test could not run
  int classes = 0, stars = 0;    // classes fitted, their stars
  int dof = 0;
  double chi2 = 0;
  double p_value = 1;            // ChiSquareSurvival(chi2, dof)
  double sigma_um = 0;           // pooled residual 1-sigma per axis (um)
  bool significant = false;      // p_value < threshold
};
ColourTest TestColourDependence(const SpectralClassAnalysis& analysis, double max_p_value);

// One class's correction field, in PolynomialDistortion's monomial order of (s, t) = (u, v) / R.
struct ClassCorrection {
  char spectral_class = '?';
  int stars = 0;
  Eigen::VectorXd du_um, dv_um;    // dD_c coefficients (um), u and v axes
  Eigen::MatrixXd covariance_um2;  // of each axis' coefficients (cov_c - cov_mean, nested fits)
  double edge_radial_um = 0;       // field_c - field_mean: mean radial component at the 4 corners (um)
  double edge_radial_sigma_um = 0;
};

struct ColourModel {
  bool in_model = false;           // the test found colour dependence: corrections apply
  std::string reason;              // why not in the model
  int degree = 1;                  // of the correction fields
  double radius_mm = 1;            // R (sensor half diagonal)
  double max_p_value = 1e-3;       // threshold used
  ColourTest test;
  std::vector<ClassCorrection> classes;  // fitted classes (filled when in_model)
};

// The test and, when it is significant, the correction of every fitted class.
ColourModel BuildColourModel(const SpectralClassAnalysis& analysis, const camera::SensorGeometry& sensor,
                             double max_p_value);

// The `colour_model` block of calibration.json: type "per_class_polynomial" (in the model) or
// "none" (with the reason); the test; per class the coefficients `du_um`, `dv_um` with their
// `terms`, covariance and edge figures; `normalisation_radius_mm`, `sign`, `reference`.
nlohmann::json ColourModelJson(const ColourModel& model);

}  // namespace starcal::analysis
