#pragma once
// Key names of calibration.json's blocks beyond the camera (SPEC section 5), spelled once: the
// writers (calibrate/calibration_io.cc, analysis/temperature.cc, analysis/colour_model.cc) and
// the readers (this module: calibration.cc, ground_models.cc, temperature_law.cc,
// colour_term.cc) both use these. The camera's own keys (model, focal_length_mm, distortion,
// ...) have one writer and one reader already: camera/camera_json.cc.
//
// Add a key here, then write and read it through the constant; a key written as a literal on
// one side only is how reader and writer drift apart.

namespace starcal::schema {

// "uncertainty": 1-sigma of the fitted parameters.
namespace uncertainty {
inline constexpr char kBlock[] = "uncertainty";
inline constexpr char kPrincipalPointXUm[] = "principal_point_x_um";
inline constexpr char kPrincipalPointYUm[] = "principal_point_y_um";
inline constexpr char kPrincipalPointXPx[] = "principal_point_x_px";
inline constexpr char kPrincipalPointYPx[] = "principal_point_y_px";
inline constexpr char kFocalLengthUm[] = "focal_length_um";
inline constexpr char kDistortionCoefficients[] = "distortion_coefficients";
}  // namespace uncertainty

// "refraction": the atmosphere's refraction estimated from the stars (ground data only).
namespace refraction {
inline constexpr char kBlock[] = "refraction";
inline constexpr char kModel[] = "model";
inline constexpr char kZenithRaDeg[] = "zenith_ra_deg";
inline constexpr char kZenithDecDeg[] = "zenith_dec_deg";
inline constexpr char kZenithSigmaDeg[] = "zenith_sigma_deg";
inline constexpr char kAArcsec[] = "a_arcsec";
inline constexpr char kASigmaArcsec[] = "a_sigma_arcsec";
inline constexpr char kBArcsec[] = "b_arcsec";
inline constexpr char kBSigmaArcsec[] = "b_sigma_arcsec";
}  // namespace refraction

// "pixel_phase": the centroid bias of the measuring chain, sine harmonics per axis (px).
namespace pixel_phase {
inline constexpr char kBlock[] = "pixel_phase";
inline constexpr char kModel[] = "model";
inline constexpr char kXSinPx[] = "x_sin_px";
inline constexpr char kXSigmaPx[] = "x_sigma_px";
inline constexpr char kYSinPx[] = "y_sin_px";
inline constexpr char kYSigmaPx[] = "y_sigma_px";
}  // namespace pixel_phase

// "temperature_model": x0, y0, f as polynomials in (T - reference) of one sensor's temperature.
namespace temperature_model {
inline constexpr char kBlock[] = "temperature_model";
inline constexpr char kType[] = "type";
inline constexpr char kTypeNone[] = "none";
inline constexpr char kTypePolynomial[] = "polynomial";
inline constexpr char kNote[] = "note";
inline constexpr char kSensor[] = "sensor";
inline constexpr char kReferenceTemperatureC[] = "reference_temperature_c";
inline constexpr char kValidRangeC[] = "valid_range_c";
inline constexpr char kFocalLengthMm[] = "focal_length_mm";
inline constexpr char kPrincipalPointUMm[] = "principal_point_u_mm";
inline constexpr char kPrincipalPointVMm[] = "principal_point_v_mm";
inline constexpr char kCoefficients[] = "coefficients";  // inside each of the three above
}  // namespace temperature_model

// "colour_model": per spectral class, a distortion-like field added to the camera's (um).
namespace colour_model {
inline constexpr char kBlock[] = "colour_model";
inline constexpr char kType[] = "type";
inline constexpr char kTypeNone[] = "none";
inline constexpr char kTypePerClassPolynomial[] = "per_class_polynomial";
inline constexpr char kDegree[] = "degree";
inline constexpr char kNormalisationRadiusMm[] = "normalisation_radius_mm";
inline constexpr char kClasses[] = "classes";
inline constexpr char kDuUm[] = "du_um";  // inside each class
inline constexpr char kDvUm[] = "dv_um";
}  // namespace colour_model

}  // namespace starcal::schema
