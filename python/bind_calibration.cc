// starcal.Calibration: a calibration.json applied to numpy arrays of pixels or directions.
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "bind_common.h"
#include "starcal/calibration/calibration.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/error.h"

namespace starcal::python {

namespace {

// The Conditions of the keyword arguments; refuses what the calibration has no model for (as
// `starcal map` does before any row) and warns, like the CLI, when the temperature is clamped.
Conditions MakeConditions(const Calibration& calibration, std::optional<double> temperature_c,
                          std::optional<std::map<std::string, double>> temperatures_c,
                          std::optional<std::string> spectral_class, bool pixel_phase) {
  Conditions c;
  c.temperature_c = temperature_c;
  if (temperatures_c) c.temperatures_c = *temperatures_c;
  if (spectral_class) {
    if (spectral_class->size() != 1 || std::string("OBAFGKM").find((*spectral_class)[0]) == std::string::npos)
      throw OptionsError("spectral_class: '" + *spectral_class + "' is not one of O, B, A, F, G, K, M");
    c.spectral_class = (*spectral_class)[0];
  }
  c.pixel_phase = pixel_phase;
  calibration.CameraFor(c);
  if (calibration.TemperatureClamped(c)) {
    const TemperatureLaw& law = calibration.temperature_law();
    const double t = temperature_c ? *temperature_c : c.temperatures_c.at(law.sensor);
    const std::string message = fmt::format(
        "{:g} C lies outside the temperature model's valid range [{:g}, {:g}] C ({}); the model is evaluated at "
        "{:g} C, as the C header does", t, law.min_c, law.max_c, law.sensor, law.ClampC(t));
    if (PyErr_WarnEx(PyExc_UserWarning, message.c_str(), 1) < 0) throw py::error_already_set();
  }
  return c;
}

// Maps each row of `input` (N, in_columns) to a row of the result (N, out_columns) with `map`,
// the GIL released. A DomainError names the row: "<what>[i]: <problem>".
template <int kIn, int kOut, class Map>
py::array_t<double> MapRows(const py::handle& input, const char* what, const Map& map) {
  bool single = false;
  const py::array_t<double> in = PointsArray(input, kIn, what, &single);
  const py::ssize_t n = in.shape(0);
  py::array_t<double> out({n, py::ssize_t{kOut}});
  const double* src = in.data();
  double* dst = out.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      try {
        map(src + i * kIn, dst + i * kOut);
      } catch (const DomainError& e) {
        throw DomainError(std::string(what) + "[" + std::to_string(i) + "]: " + e.what());
      }
    }
  }
  if (single) return out.reshape({py::ssize_t{kOut}});
  return out;
}

const char* const kConditionsDoc =
    "temperature_c: temperature (C) of the calibration's temperature-model sensor (f, x0, y0 from its law, "
    "clamped to its valid range with a warning; an error when the calibration has no temperature model). "
    "temperatures_c: {sensor: C} instead of temperature_c. spectral_class: 'B', 'A', 'F', 'G', 'K' or 'M' "
    "(the calibration's colour term; an error when it has none for that class). pixel_phase: the pixels are "
    "centroids measured like the calibration's own (same detector and centroider): corrected by its "
    "pixel_phase block.";

}  // namespace

void BindCalibration(py::module_& m) {
  py::class_<Calibration> c(m, "Calibration",
                            "A calibrated camera as calibration.json holds it (SPEC eq. (1) camera, temperature "
                            "law, colour term, pixel phase, ground models), applied to pixels or directions. "
                            "Pixels are (x, y) = (column, row), 0-based, pixel centres at integers; directions "
                            "are camera-frame unit vectors (+Z boresight, +X columns, +Y rows).");
  c.def_static(
      "load", [](const py::object& path) { return Calibration::Load(PathOf(path)); }, py::arg("path"),
               "Reads a calibration.json (as `starcal calibrate` writes it). Raises InputError naming the file and "
               "the key for a missing or malformed file.");
  c.def_static(
      "from_json",
      [](const py::object& calibration, const std::string& source) {
        return Calibration::FromJson(JsonFromPython(calibration, source.c_str()), source);
      },
      py::arg("calibration"), py::arg("source") = "calibration",
      "A Calibration from a parsed calibration.json (a dict); `source` names it in errors.");
  c.def(
      "direction_from_pixel",
      [](const Calibration& self, const py::object& xy, std::optional<double> temperature_c,
         std::optional<std::map<std::string, double>> temperatures_c, std::optional<std::string> spectral_class,
         bool pixel_phase) {
        const Conditions conditions = MakeConditions(self, temperature_c, temperatures_c, spectral_class, pixel_phase);
        return MapRows<2, 3>(xy, "xy", [&](const double* p, double* d) {
          const Eigen::Vector3d v = self.DirectionFromPixel(Eigen::Vector2d(p[0], p[1]), conditions);
          d[0] = v.x(), d[1] = v.y(), d[2] = v.z();
        });
      },
      py::arg("xy"), py::kw_only(), py::arg("temperature_c") = py::none(), py::arg("temperatures_c") = py::none(),
      py::arg("spectral_class") = py::none(), py::arg("pixel_phase") = false,
      (std::string("Unit directions (N, 3) of pixel positions xy (N, 2) (or (3,) for one (2,) point), as "
                   "`starcal map --pixels`. Raises DomainError (a ValueError) naming the row for a non-finite "
                   "pixel or one outside the sensor's domain. ") + kConditionsDoc).c_str());
  c.def(
      "pixel_from_direction",
      [](const Calibration& self, const py::object& dirs, std::optional<double> temperature_c,
         std::optional<std::map<std::string, double>> temperatures_c, std::optional<std::string> spectral_class,
         bool pixel_phase) {
        const Conditions conditions = MakeConditions(self, temperature_c, temperatures_c, spectral_class, pixel_phase);
        return MapRows<3, 2>(dirs, "dirs", [&](const double* d, double* p) {
          const Eigen::Vector2d v = self.PixelFromDirection(Eigen::Vector3d(d[0], d[1], d[2]), conditions);
          p[0] = v.x(), p[1] = v.y();
        });
      },
      py::arg("dirs"), py::kw_only(), py::arg("temperature_c") = py::none(), py::arg("temperatures_c") = py::none(),
      py::arg("spectral_class") = py::none(), py::arg("pixel_phase") = false,
      (std::string("Pixel positions (N, 2) where directions dirs (N, 3) (camera frame, any length) are measured, "
                   "as `starcal map --directions`; the inverse of direction_from_pixel to 1e-9 px. Raises "
                   "DomainError naming the row for non-finite directions, directions behind the camera or outside "
                   "the field. ") + kConditionsDoc).c_str());
  c.def_property_readonly("f", &Calibration::focal_length_mm, "Focal length f of the reference camera (mm).");
  c.def_property_readonly("focal_length_mm", &Calibration::focal_length_mm, "Same as f (mm).");
  c.def_property_readonly(
      "principal_point_px",
      [](const Calibration& self) {
        const Eigen::Vector2d p = self.principal_point_px();
        return py::make_tuple(p.x(), p.y());
      },
      "Principal point (x0, y0) of the reference camera (px).");
  c.def_property_readonly(
      "distortion",
      [](const Calibration& self) {
        const nlohmann::json j = camera::ToJson(self.camera());
        return j.contains("distortion") ? PythonFromJson(j["distortion"]) : py::object(py::none());
      },
      "The distortion of the reference camera as calibration.json writes it (a dict: type, degree, "
      "terms in um ...).");
  c.def_property_readonly(
      "camera", [](const Calibration& self) { return PythonFromJson(camera::ToJson(self.camera())); },
      "The reference camera as a dict (the camera keys of calibration.json).");
  c.def_property_readonly(
      "image_size_px",
      [](const Calibration& self) { return py::make_tuple(self.sensor().width_px, self.sensor().height_px); },
      "Sensor size (width, height) in px.");
  c.def_property_readonly("pixel_pitch_um", [](const Calibration& self) { return self.sensor().pixel_pitch_um; },
                          "Pixel pitch (um).");
  c.def_property_readonly(
      "uncertainty",
      [](const Calibration& self) -> py::object {
        const CalibrationUncertainty& u = self.uncertainty();
        if (!u.known) return py::none();
        py::dict d;
        d["principal_point_x_px"] = u.principal_point_x_px;
        d["principal_point_y_px"] = u.principal_point_y_px;
        d["focal_length_um"] = u.focal_length_um;
        return std::move(d);
      },
      "1-sigma of the reference camera's parameters: dict principal_point_x_px, principal_point_y_px, "
      "focal_length_um; None when the file has no uncertainty block.");
  c.def_property_readonly(
      "temperature_law",
      [](const Calibration& self) -> py::object {
        const TemperatureLaw& law = self.temperature_law();
        if (!law.in_model) return py::none();
        py::dict d;
        d["sensor"] = law.sensor;
        d["reference_c"] = law.reference_c;
        d["min_c"] = law.min_c;
        d["max_c"] = law.max_c;
        d["focal_length_mm"] = law.focal_length_mm;
        d["principal_point_u_mm"] = law.principal_point_u_mm;
        d["principal_point_v_mm"] = law.principal_point_v_mm;
        return std::move(d);
      },
      "The temperature law (dict: sensor, reference_c, valid range min_c..max_c, polynomial coefficients of f, "
      "u0, v0 in mm per C^k); None without one.");
  c.def_property_readonly("source", &Calibration::source, "The file (or name) the calibration came from.");
  c.def("__repr__", [](const Calibration& self) {
    const Eigen::Vector2d p = self.principal_point_px();
    return fmt::format("<starcal.Calibration {} x {} px, f = {:.6f} mm, x0 = {:.3f} px, y0 = {:.3f} px ({})>",
                       self.sensor().width_px, self.sensor().height_px, self.focal_length_mm(), p.x(), p.y(),
                       self.source());
  });
}

}  // namespace starcal::python
