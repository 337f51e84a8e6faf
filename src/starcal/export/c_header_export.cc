#include "starcal/export/c_header_export.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fmt/format.h>
#include <utility>

#include "starcal/core/error.h"
#include "starcal/export/polynomial2.h"

namespace starcal::exports {
namespace {

std::string Number(double v) { return fmt::format("{:.17e}", v); }

// Distortion coefficients (um) of a model at the given (i, j) terms.
void CoefficientsUm(const camera::CameraModel& model, const std::vector<std::pair<int, int>>& terms,
                    std::vector<double>* du_um, std::vector<double>* dv_um) {
  Polynomial2 du_mm, dv_mm;
  DistortionPolynomialsMm(model, &du_mm, &dv_mm);
  du_um->clear();
  dv_um->clear();
  for (const auto& [i, j] : terms) {
    du_um->push_back(du_mm.coefficient(i, j) * 1e3);
    dv_um->push_back(dv_mm.coefficient(i, j) * 1e3);
  }
}

// Terms with a non-zero coefficient in any of the models, in starcal's monomial order.
std::vector<std::pair<int, int>> UsedTerms(const std::vector<const camera::CameraModel*>& models) {
  int degree = 0;
  std::vector<std::pair<Polynomial2, Polynomial2>> polys;
  for (const auto* m : models) {
    Polynomial2 du, dv;
    DistortionPolynomialsMm(*m, &du, &dv);
    degree = std::max({degree, du.degree(), dv.degree()});
    polys.emplace_back(du, dv);
  }
  std::vector<std::pair<int, int>> terms;
  for (int n = 0; n <= degree; ++n)
    for (int j = 0; j <= n; ++j) {
      bool used = false;
      for (const auto& [du, dv] : polys)
        used = used || du.coefficient(n - j, j) != 0.0 || dv.coefficient(n - j, j) != 0.0;
      if (used) terms.push_back({n - j, j});
    }
  if (terms.empty()) terms.push_back({0, 0});  // C has no empty arrays
  return terms;
}

std::string List(const std::vector<double>& values) {
  std::string s = "{";
  for (size_t k = 0; k < values.size(); ++k) s += (k ? ", " : "") + Number(values[k]);
  return s + "}";
}

}  // namespace

bool CHeaderTextSafe(const std::string& text) {
  for (char c : text)
    if (c < 0x20 || c > 0x7e || c == '"' || c == '\\' || c == '*' || c == '?') return false;
  return true;
}

bool CHeaderOptions::IsValid(std::string* error) const {
  bool ok = !prefix.empty() && !std::isdigit(static_cast<unsigned char>(prefix[0]));
  for (char c : prefix) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
  if (ok) return true;
  if (error != nullptr) *error = "prefix '" + prefix + "' is not a C identifier";
  return false;
}

std::string CHeader(const camera::CameraModel& model, const TemperatureTable* table,
                    const CHeaderOptions& options) {
  std::string problem;
  if (!options.IsValid(&problem)) throw OptionsError("C header export: " + problem);
  if (!model.IsValid(&problem)) throw OptionsError("C header export: " + problem);
  const bool with_table = table != nullptr && !table->empty();
  std::vector<const camera::CameraModel*> models{&model};
  if (with_table) {
    if (table->temperatures_c.size() < 2 || table->models.size() != table->temperatures_c.size())
      throw OptionsError("C header export: a temperature table needs >= 2 rows, one model each");
    if (!CHeaderTextSafe(table->sensor))
      throw OptionsError("C header export: the sensor name is not printable ASCII without \", \\, * or ?");
    for (size_t k = 0; k < table->models.size(); ++k) {
      const auto& m = table->models[k];
      if (!m.IsValid(&problem)) throw OptionsError("C header export: table row " + std::to_string(k) + ": " + problem);
      if (m.sensor.width_px != model.sensor.width_px || m.sensor.height_px != model.sensor.height_px ||
          m.sensor.pixel_pitch_um != model.sensor.pixel_pitch_um || m.sensor.parity != model.sensor.parity)
        throw OptionsError("C header export: table rows must share the calibration's sensor");
      if (k > 0 && !(table->temperatures_c[k] > table->temperatures_c[k - 1]))
        throw OptionsError("C header export: table temperatures must increase");
      models.push_back(&m);
    }
  }
  const std::vector<std::pair<int, int>> terms = UsedTerms(models);
  int max_power = 0;
  for (const auto& [i, j] : terms) max_power = std::max({max_power, i, j});
  std::string p = options.prefix;
  std::string upper = p;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  const auto& sensor = model.sensor;
  const Eigen::Vector2d centre = sensor.CentrePx();
  const Eigen::Vector2d pp_px = model.principal_point_px();
  std::vector<double> du, dv;
  CoefficientsUm(model, terms, &du, &dv);

  std::string h;
  h += "/* Camera model for on-board software, written by starcal " STARCAL_VERSION ".\n";
  if (!options.source_note.empty()) h += " * Source: " + options.source_note + "\n";
  h += " * Pixels (x, y) = (column, row), 0-based, integers at pixel centres. Camera frame: +Z\n"
       " * boresight, +X along +u, +Y increasing row. Model (Smetanin et al. 2017):\n"
       " *   (u, v) = (c (x - cx), y - cy) * pitch [mm],  (s, t) = (u, v) / R,\n"
       " *   c = column_sign: +1 normal readout (+u increasing column), -1 mirrored (parity flipped),\n"
       " *   Du = sum du_um[k] s^i[k] t^j[k] * 1e-3 [mm] (Dv likewise),\n"
       " *   dir = normalise(u + Du - u0, v + Dv - v0, f).\n"
       " * C99; include <math.h>. */\n";
  h += "#ifndef " + upper + "_H_\n#define " + upper + "_H_\n\n#include <math.h>\n\n";
  h += fmt::format("#define {}_WIDTH_PX {}\n#define {}_HEIGHT_PX {}\n", upper, sensor.width_px, upper, sensor.height_px);
  h += fmt::format("#define {}_NUM_TERMS {}\n#define {}_MAX_POWER {}\n\n", upper, terms.size(), upper, max_power);
  h += fmt::format("/* Readout parity: 1 when the sensor x axis is reversed before the model. */\n"
                   "#define {}_PARITY_FLIPPED {}\n", upper, sensor.parity == Parity::kFlipped ? 1 : 0);
  h += "static const double " + p + "_column_sign = " + Number(sensor.ColumnSign()) + ";\n";
  h += "/* Pixel pitch (mm), sensor centre ((W-1)/2, (H-1)/2) (px), normalisation radius R (mm). */\n";
  h += "static const double " + p + "_pixel_pitch_mm = " + Number(sensor.pixel_pitch_mm()) + ";\n";
  h += "static const double " + p + "_centre_px[2] = " + List({centre.x(), centre.y()}) + ";\n";
  h += "static const double " + p + "_norm_radius_mm = " + Number(sensor.NormalisationRadiusMm()) + ";\n";
  h += "/* Focal length (mm); principal point as offset from the centre (mm) and in pixels. */\n";
  h += "static const double " + p + "_focal_length_mm = " + Number(model.focal_length_mm) + ";\n";
  h += "static const double " + p + "_principal_point_mm[2] = " +
       List({model.principal_point_mm.x(), model.principal_point_mm.y()}) + ";\n";
  h += "static const double " + p + "_principal_point_px[2] = " + List({pp_px.x(), pp_px.y()}) + ";\n";
  h += "/* Distortion terms s^i t^j and their coefficients (um). */\n";
  std::string pow_s = "{", pow_t = "{";
  for (size_t k = 0; k < terms.size(); ++k) {
    pow_s += (k ? ", " : "") + std::to_string(terms[k].first);
    pow_t += (k ? ", " : "") + std::to_string(terms[k].second);
  }
  h += "static const int " + p + "_term_power_s[" + upper + "_NUM_TERMS] = " + pow_s + "};\n";
  h += "static const int " + p + "_term_power_t[" + upper + "_NUM_TERMS] = " + pow_t + "};\n";
  h += "static const double " + p + "_du_um[" + upper + "_NUM_TERMS] = " + List(du) + ";\n";
  h += "static const double " + p + "_dv_um[" + upper + "_NUM_TERMS] = " + List(dv) + ";\n\n";

  h += "/* Unit vector (camera frame) of a measured pixel for given intrinsics and coefficients. */\n";
  h += "static inline void " + p + "_direction_from_pixel_with(\n"
       "    double focal_length_mm, double u0_mm, double v0_mm, const double* du_um,\n"
       "    const double* dv_um, double x_px, double y_px, double dir_cam[3]) {\n";
  h += "  const double u_mm = " + p + "_column_sign * (x_px - " + p + "_centre_px[0]) * " + p + "_pixel_pitch_mm;\n";
  h += "  const double v_mm = (y_px - " + p + "_centre_px[1]) * " + p + "_pixel_pitch_mm;\n";
  h += "  const double s = u_mm / " + p + "_norm_radius_mm, t = v_mm / " + p + "_norm_radius_mm;\n";
  h += "  double s_pow[" + upper + "_MAX_POWER + 1], t_pow[" + upper + "_MAX_POWER + 1];\n";
  h += "  double du = 0.0, dv = 0.0, xt, yt, inv_norm;\n  int k;\n";
  h += "  s_pow[0] = 1.0;\n  t_pow[0] = 1.0;\n";
  h += "  for (k = 1; k <= " + upper + "_MAX_POWER; ++k) {\n"
       "    s_pow[k] = s_pow[k - 1] * s;\n    t_pow[k] = t_pow[k - 1] * t;\n  }\n";
  h += "  for (k = 0; k < " + upper + "_NUM_TERMS; ++k) {\n";
  h += "    const double m = s_pow[" + p + "_term_power_s[k]] * t_pow[" + p + "_term_power_t[k]];\n";
  h += "    du += du_um[k] * m;\n    dv += dv_um[k] * m;\n  }\n";
  h += "  xt = u_mm + 1e-3 * du - u0_mm;\n  yt = v_mm + 1e-3 * dv - v0_mm;\n";
  h += "  inv_norm = 1.0 / sqrt(xt * xt + yt * yt + focal_length_mm * focal_length_mm);\n";
  h += "  dir_cam[0] = xt * inv_norm;\n  dir_cam[1] = yt * inv_norm;\n  dir_cam[2] = focal_length_mm * inv_norm;\n}\n\n";
  h += "/* Unit vector (camera frame) of a measured pixel (x_px, y_px), calibration values. */\n";
  h += "static inline void " + p + "_direction_from_pixel(double x_px, double y_px, double dir_cam[3]) {\n";
  h += "  " + p + "_direction_from_pixel_with(" + p + "_focal_length_mm, " + p + "_principal_point_mm[0],\n"
       "      " + p + "_principal_point_mm[1], " + p + "_du_um, " + p + "_dv_um, x_px, y_px, dir_cam);\n}\n";

  if (with_table) {
    const size_t n = table->temperatures_c.size();
    h += fmt::format("\n/* Temperature-indexed model: sensor {}, {} rows from {} C to {} C. */\n",
                     table->sensor, n, table->temperatures_c.front(), table->temperatures_c.back());
    h += fmt::format("#define {}_NUM_TEMPERATURES {}\n", upper, n);
    h += "static const char " + p + "_temperature_sensor[] = \"" + table->sensor + "\";\n";
    h += "static const double " + p + "_table_temperature_c[" + upper + "_NUM_TEMPERATURES] = " +
         List(table->temperatures_c) + ";\n";
    std::vector<double> f, u0, v0;
    for (const auto& m : table->models) {
      f.push_back(m.focal_length_mm);
      u0.push_back(m.principal_point_mm.x());
      v0.push_back(m.principal_point_mm.y());
    }
    h += "static const double " + p + "_table_focal_length_mm[" + upper + "_NUM_TEMPERATURES] = " + List(f) + ";\n";
    h += "static const double " + p + "_table_u0_mm[" + upper + "_NUM_TEMPERATURES] = " + List(u0) + ";\n";
    h += "static const double " + p + "_table_v0_mm[" + upper + "_NUM_TEMPERATURES] = " + List(v0) + ";\n";
    std::string du_rows, dv_rows;
    for (size_t k = 0; k < n; ++k) {
      std::vector<double> du_k, dv_k;
      CoefficientsUm(table->models[k], terms, &du_k, &dv_k);
      du_rows += "    " + List(du_k) + (k + 1 < n ? ",\n" : "\n");
      dv_rows += "    " + List(dv_k) + (k + 1 < n ? ",\n" : "\n");
    }
    h += "static const double " + p + "_table_du_um[" + upper + "_NUM_TEMPERATURES][" + upper +
         "_NUM_TERMS] = {\n" + du_rows + "};\n";
    h += "static const double " + p + "_table_dv_um[" + upper + "_NUM_TEMPERATURES][" + upper +
         "_NUM_TERMS] = {\n" + dv_rows + "};\n\n";
    h += "/* Unit vector (camera frame) of a measured pixel at a temperature (C) of the sensor above:\n"
         " * every parameter interpolated linearly between table rows, clamped at the ends. */\n";
    h += "static inline void " + p + "_direction_from_pixel_at(double x_px, double y_px,\n"
         "                                                  double temperature_c, double dir_cam[3]) {\n";
    h += "  const double* temps = " + p + "_table_temperature_c;\n";
    h += "  double w = 0.0, du[" + upper + "_NUM_TERMS], dv[" + upper + "_NUM_TERMS];\n  int row = 0, k;\n";
    h += "  if (temperature_c >= temps[" + upper + "_NUM_TEMPERATURES - 1]) {\n"
         "    row = " + upper + "_NUM_TEMPERATURES - 2;\n    w = 1.0;\n"
         "  } else if (temperature_c > temps[0]) {\n"
         "    while (temperature_c > temps[row + 1]) ++row;\n"
         "    w = (temperature_c - temps[row]) / (temps[row + 1] - temps[row]);\n  }\n";
    h += "  for (k = 0; k < " + upper + "_NUM_TERMS; ++k) {\n";
    h += "    du[k] = (1.0 - w) * " + p + "_table_du_um[row][k] + w * " + p + "_table_du_um[row + 1][k];\n";
    h += "    dv[k] = (1.0 - w) * " + p + "_table_dv_um[row][k] + w * " + p + "_table_dv_um[row + 1][k];\n  }\n";
    h += "  " + p + "_direction_from_pixel_with(\n";
    h += "      (1.0 - w) * " + p + "_table_focal_length_mm[row] + w * " + p + "_table_focal_length_mm[row + 1],\n";
    h += "      (1.0 - w) * " + p + "_table_u0_mm[row] + w * " + p + "_table_u0_mm[row + 1],\n";
    h += "      (1.0 - w) * " + p + "_table_v0_mm[row] + w * " + p + "_table_v0_mm[row + 1], du, dv, x_px,\n";
    h += "      y_px, dir_cam);\n}\n";
  }
  h += "\n#endif /* " + upper + "_H_ */\n";
  return h;
}

}  // namespace starcal::exports
