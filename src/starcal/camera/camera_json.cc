#include "starcal/camera/camera_json.h"

#include <cmath>
#include <set>
#include <utility>

#include "starcal/camera/gauge.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"

namespace starcal::camera {
namespace {

using nlohmann::json;

// Gauge components above this (um) mean the polynomial is not in the gauge-fixed space.
constexpr double kGaugeFixedToleranceUm = 1e-6;

json Pair(double a, double b) { return json::array({a, b}); }

json NormalisationJson(const SensorGeometry& sensor) {
  const Eigen::Vector2d centre = sensor.CentrePx();
  return {{"radius_mm", sensor.NormalisationRadiusMm()},
          {"centre", "sensor centre ((W-1)/2, (H-1)/2) px; s = u / radius, t = v / radius"},
          {"centre_px", Pair(centre.x(), centre.y())}};
}

json PolynomialJson(const CameraModel& model) {
  const GaugeFixedPolynomial gauge(model.polynomial_degree, model.sensor);
  const GaugeComponentsUm components = gauge.GaugeComponents(model.FullPolynomialCoeffsUm());
  const bool gauge_fixed = components.AsVector().cwiseAbs().maxCoeff() < kGaugeFixedToleranceUm;
  json out;
  out["type"] = DistortionKindName(model.distortion_kind);
  out["gauge"] = gauge_fixed ? std::string("fixed: ") + GaugeFixedPolynomial::Description()
                             : std::string("not fixed: full polynomial; its components along "
                                           "the gauge fields are in gauge_components_um");
  out["gauge_components_um"] = {{"du0", components.du0_um},
                                {"dv0", components.dv0_um},
                                {"scale", components.scale_um},
                                {"rotation", components.rotation_um},
                                {"tilt_x", components.tilt_x_um},
                                {"tilt_y", components.tilt_y_um}};
  out["degree"] = model.polynomial_degree;
  out["normalisation"] = NormalisationJson(model.sensor);
  out["form"] =
      "x_corrected = x + Dx(s, t), Dx = sum coefficient_um * s^i * t^j (um), same for y; "
      "(x, y) measured";
  json terms = json::array();
  const int n = PolynomialDistortion::NumTerms(model.polynomial_degree);
  for (int axis = 0; axis < 2; ++axis) {
    const Eigen::VectorXd& coeffs = axis == 0 ? model.du_coeffs_um : model.dv_coeffs_um;
    for (int k = 0; k < n; ++k) {
      int i, j;
      PolynomialDistortion::TermPowers(k, &i, &j);
      terms.push_back({{"axis", axis == 0 ? "dx" : "dy"},
                       {"term", PolynomialDistortion::TermName(i, j)},
                       {"i", i},
                       {"j", j},
                       {"coefficient_um", coeffs(k)}});
    }
  }
  out["terms"] = std::move(terms);
  return out;
}

json BrownConradyJson(const CameraModel& model) {
  json params;
  for (int k = 0; k < BrownConradyDistortion::kNumParams; ++k) {
    params[BrownConradyDistortion::ParamName(k)] = model.brown_conrady_params[k];
  }
  return {{"type", DistortionKindName(model.distortion_kind)},
          {"gauge", "not fixed: Brown-Conrady parameters (their scale and shift parts are "
                    "not separated from f and the principal point)"},
          {"normalisation", NormalisationJson(model.sensor)},
          {"form", "Du = u (k1 r^2 + k2 r^4 + k3 r^6) + R (p1 (r^2 + 2 s^2) + 2 p2 s t), "
                   "Dv = v (k1 r^2 + k2 r^4 + k3 r^6) + R (p2 (r^2 + 2 t^2) + 2 p1 s t), "
                   "(s, t) = (u, v) / R, r^2 = s^2 + t^2, parameters dimensionless"},
          {"parameters", std::move(params)}};
}

using Reader = JsonReader;  // core/json_reader.h

void ReadPolynomial(const Reader& reader, const json& distortion, CameraModel* model) {
  const int degree = reader.Integer(distortion, "degree", "distortion");
  if (degree < PolynomialDistortion::kMinDegree || degree > PolynomialDistortion::kMaxDegree) {
    reader.Fail("distortion.degree", "must be in [1, 8], got " + std::to_string(degree));
  }
  const int n = PolynomialDistortion::NumTerms(degree);
  model->polynomial_degree = degree;
  model->du_coeffs_um = Eigen::VectorXd::Zero(n);
  model->dv_coeffs_um = Eigen::VectorXd::Zero(n);
  const json& terms = reader.Get(distortion, "terms", "distortion");
  if (!terms.is_array()) reader.Fail("distortion.terms", "must be an array");
  // An empty list would be a distortion-free camera in disguise: a pinhole says type "none".
  if (terms.empty()) reader.Fail("distortion.terms", "is empty (a camera without distortion has type \"none\")");
  std::set<std::pair<int, int>> seen;
  for (size_t index = 0; index < terms.size(); ++index) {
    const std::string path = "distortion.terms[" + std::to_string(index) + "]";
    const json& term = terms[index];
    const std::string axis = reader.String(term, "axis", path);
    if (axis != "dx" && axis != "dy") reader.Fail(path + ".axis", "must be \"dx\" or \"dy\"");
    const int i = reader.Integer(term, "i", path);
    const int j = reader.Integer(term, "j", path);
    if (i < 0 || j < 0 || i + j > degree) {
      reader.Fail(path, "powers i, j must be >= 0 with i + j <= degree " + std::to_string(degree));
    }
    if (term.contains("term") && term["term"] != PolynomialDistortion::TermName(i, j)) {
      reader.Fail(path + ".term", "does not match i, j (expected \"" +
                                      PolynomialDistortion::TermName(i, j) + "\")");
    }
    const int k = PolynomialDistortion::TermIndex(i, j);
    const int axis_index = axis == "dx" ? 0 : 1;
    if (!seen.insert({axis_index, k}).second) reader.Fail(path, "repeats an earlier term");
    const double coefficient = reader.Number(term, "coefficient_um", path);
    (axis_index == 0 ? model->du_coeffs_um : model->dv_coeffs_um)(k) = coefficient;
  }
}

void ReadBrownConrady(const Reader& reader, const json& distortion, CameraModel* model) {
  const json& params = reader.Get(distortion, "parameters", "distortion");
  for (int k = 0; k < BrownConradyDistortion::kNumParams; ++k) {
    model->brown_conrady_params[k] =
        reader.Number(params, BrownConradyDistortion::ParamName(k), "distortion.parameters");
  }
}

}  // namespace

json ToJson(const CameraModel& model) {
  std::string error;
  if (!model.IsValid(&error)) throw OptionsError("camera model to JSON: " + error);
  const Eigen::Vector2d pp_px = model.principal_point_px();
  json out;
  out["model"] = {{"name", kCameraModelName}, {"version", kCameraModelVersion}};
  out["image_size_px"] = json::array({model.sensor.width_px, model.sensor.height_px});
  out["pixel_pitch_um"] = model.sensor.pixel_pitch_um;
  out["focal_length_mm"] = model.focal_length_mm;
  out["principal_point_px"] = Pair(pp_px.x(), pp_px.y());
  out["principal_point_offset_mm"] = Pair(model.principal_point_mm.x(),
                                          model.principal_point_mm.y());
  // Written only for a mirrored readout, so files of normal cameras stay as they were.
  if (model.sensor.parity == Parity::kFlipped) {
    out["parity"] = ParityName(model.sensor.parity);
    out["parity_convention"] = kFlippedParityConvention;
  }
  switch (model.distortion_kind) {
    case DistortionKind::kNone:
      out["distortion"] = {{"type", DistortionKindName(model.distortion_kind)}};
      break;
    case DistortionKind::kPolynomial:
      out["distortion"] = PolynomialJson(model);
      break;
    case DistortionKind::kBrownConrady:
      out["distortion"] = BrownConradyJson(model);
      break;
  }
  return out;
}

CameraModel CameraModelFromJson(const json& in, const std::string& source) {
  const Reader reader(source);
  if (!in.is_object()) reader.Fail("camera model", "is not a JSON object");
  const json& model_json = reader.Get(in, "model", "");
  const std::string name = reader.String(model_json, "name", "model");
  if (name != kCameraModelName) {
    reader.Fail("model.name", "is \"" + name + "\", expected \"" + kCameraModelName + "\"");
  }
  const int version = reader.Integer(model_json, "version", "model");
  if (version != kCameraModelVersion) {
    reader.Fail("model.version", "is " + std::to_string(version) + ", this starcal reads " +
                                     std::to_string(kCameraModelVersion));
  }
  CameraModel model;
  const json& size = reader.Get(in, "image_size_px", "");
  if (!size.is_array() || size.size() != 2 || !size[0].is_number_integer() ||
      !size[1].is_number_integer()) {
    reader.Fail("image_size_px", "must be an array of two integers [W, H]");
  }
  model.sensor.width_px = size[0].get<int>();
  model.sensor.height_px = size[1].get<int>();
  model.sensor.pixel_pitch_um = reader.Number(in, "pixel_pitch_um", "");
  if (in.contains("parity")) {
    const std::string parity = reader.String(in, "parity", "");
    if (parity == "flipped") model.sensor.parity = Parity::kFlipped;
    else if (parity != "normal") reader.Fail("parity", "is \"" + parity + "\", expected normal or flipped");
  }
  model.focal_length_mm = reader.Number(in, "focal_length_mm", "");
  model.principal_point_mm = reader.NumberPair(in, "principal_point_offset_mm", "");
  std::string error;
  if (!model.sensor.IsValid(&error)) reader.Fail("image_size_px/pixel_pitch_um", error);
  if (in.contains("principal_point_px")) {
    const Eigen::Vector2d pp_px = reader.NumberPair(in, "principal_point_px", "");
    if ((pp_px - model.principal_point_px()).norm() > 1e-6) {
      reader.Fail("principal_point_px", "disagrees with principal_point_offset_mm");
    }
  }
  const json& distortion = reader.Get(in, "distortion", "");
  const std::string type = reader.String(distortion, "type", "distortion");
  if (!DistortionKindFromName(type, &model.distortion_kind)) {
    reader.Fail("distortion.type", "is \"" + type +
                                       "\", expected none, polynomial or brown_conrady");
  }
  if (model.distortion_kind == DistortionKind::kPolynomial) {
    ReadPolynomial(reader, distortion, &model);
  } else if (model.distortion_kind == DistortionKind::kBrownConrady) {
    ReadBrownConrady(reader, distortion, &model);
  }
  if (!model.IsValid(&error)) reader.Fail("camera model", error);
  return model;
}

}  // namespace starcal::camera
