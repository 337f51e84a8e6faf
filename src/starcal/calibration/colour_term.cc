#include "starcal/calibration/colour_term.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "starcal/calibration/calibration_schema.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"

namespace starcal {
namespace {

using camera::PolynomialDistortion;
namespace C = schema::colour_model;
constexpr const char* kColourBlock = C::kBlock;

Eigen::VectorXd ReadField(const JsonReader& reader, const nlohmann::json& cls, const char* key, int terms,
                          const std::string& path) {
  const std::vector<double> v = reader.NumberArray(cls, key, path);
  if (static_cast<int>(v.size()) != terms)
    reader.Fail(JsonReader::Join(path, key), fmt::format("must be an array of {} numbers", terms));
  for (double x : v)
    if (!std::isfinite(x)) reader.Fail(JsonReader::Join(path, key), "must be finite numbers");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), terms);
}

}  // namespace

ColourTerm ColourTerm::FromJson(const nlohmann::json& block, const std::string& source) {
  const JsonReader reader(source);
  ColourTerm term;
  if (block.is_null()) return term;
  if (!block.is_object()) reader.Fail(kColourBlock, "is not a JSON object");
  const std::string type = block.contains(C::kType) ? reader.String(block, C::kType, kColourBlock) : C::kTypeNone;
  if (type == C::kTypeNone) return term;
  if (type != C::kTypePerClassPolynomial) reader.Fail(JsonReader::Join(kColourBlock, C::kType), "'" + type + "' is not supported");
  term.in_model = true;
  term.degree = reader.Integer(block, C::kDegree, kColourBlock);
  if (term.degree < 0 || term.degree > PolynomialDistortion::kMaxDegree)
    reader.Fail(JsonReader::Join(kColourBlock, C::kDegree), fmt::format("{} is outside 0..{}", term.degree, PolynomialDistortion::kMaxDegree));
  term.radius_mm = reader.Number(block, C::kNormalisationRadiusMm, kColourBlock);
  if (!(term.radius_mm > 0) || !std::isfinite(term.radius_mm))
    reader.Fail(JsonReader::Join(kColourBlock, C::kNormalisationRadiusMm), "must be a positive number");
  const nlohmann::json& classes = reader.Get(block, C::kClasses, kColourBlock);
  if (!classes.is_object()) reader.Fail(JsonReader::Join(kColourBlock, C::kClasses), "is not a JSON object");
  const int terms = PolynomialDistortion::NumTerms(term.degree);
  for (const auto& [name, cls] : classes.items()) {
    const std::string path = JsonReader::Join(JsonReader::Join(kColourBlock, C::kClasses), name);
    if (name.size() != 1) reader.Fail(path, "is not a one-letter spectral class");
    term.classes[name[0]] = Field{ReadField(reader, cls, C::kDuUm, terms, path), ReadField(reader, cls, C::kDvUm, terms, path)};
  }
  return term;
}

std::string ColourTerm::ClassNames() const {
  std::string names;
  for (const auto& [c, field] : classes) names += c;
  return names;
}

camera::CameraModel ColourTerm::CameraFor(const camera::CameraModel& camera, char spectral_class,
                                          const std::string& source) const {
  if (!in_model) throw InputError(source, "has no colour term (colour_model type none) for a spectral class");
  const auto it = classes.find(spectral_class);
  if (it == classes.end())
    throw InputError(source, fmt::format("the colour term has no class '{}' (classes: {})", spectral_class,
                                   classes.empty() ? std::string("none") : ClassNames()));
  const double camera_radius = camera.sensor.NormalisationRadiusMm();
  if (!(std::abs(radius_mm - camera_radius) <= 1e-9 * camera_radius))
    throw InputError(source, fmt::format("colour_model.normalisation_radius_mm {} differs from the sensor's {}",
                                         radius_mm, camera_radius));
  camera::CameraModel c = camera;
  if (c.distortion_kind == camera::DistortionKind::kNone) {
    c.distortion_kind = camera::DistortionKind::kPolynomial;
    c.polynomial_degree = std::max(degree, PolynomialDistortion::kMinDegree);
    c.du_coeffs_um = Eigen::VectorXd::Zero(PolynomialDistortion::NumTerms(c.polynomial_degree));
    c.dv_coeffs_um = c.du_coeffs_um;
  }
  if (c.distortion_kind != camera::DistortionKind::kPolynomial)
    throw InputError(source, "the colour term needs a polynomial distortion; this calibration's is " +
                                 std::string(camera::DistortionKindName(c.distortion_kind)));
  if (c.polynomial_degree < degree)
    throw InputError(source, fmt::format("colour term of degree {} does not fit a degree-{} distortion", degree,
                                         c.polynomial_degree));
  // The monomial order is by total degree, so a lower degree's terms are a prefix.
  const int terms = PolynomialDistortion::NumTerms(degree);
  c.du_coeffs_um.head(terms) += it->second.du_um;
  c.dv_coeffs_um.head(terms) += it->second.dv_um;
  std::string error;
  if (!c.IsValid(&error)) throw InputError(source, "the colour term gives an invalid camera: " + error);
  return c;
}

}  // namespace starcal
