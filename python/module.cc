// The `starcal` Python module: star-tracker calibration on numpy arrays (docs/python.md).
#include "bind_common.h"

#include <Python.h>

#include "starcal/core/error.h"

namespace starcal::python {

namespace {

// The module's exception classes, created in BindErrors (owned by the module).
PyObject* g_error = nullptr;
PyObject* g_input_error = nullptr;
PyObject* g_options_error = nullptr;
PyObject* g_domain_error = nullptr;
PyObject* g_solve_error = nullptr;

// A new exception class `starcal.<name>` with the given bases and docstring, added to `module`.
PyObject* NewException(py::module_& module, const char* name, const py::tuple& bases, const char* doc) {
  const std::string qualified = std::string("starcal.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  module.add_object(name, py::handle(type));  // the module holds a reference; keep ours too
  return type;
}

}  // namespace

py::array_t<double> PointsArray(const py::handle& points, int columns, const char* what, bool* single) {
  py::array raw = py::array::ensure(points);
  if (!raw) throw OptionsError(std::string(what) + ": not an array of numbers");
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw OptionsError(std::string(what) + ": dtype " + std::string(py::str(raw.dtype())) + " is not numeric");
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (!a) throw OptionsError(std::string(what) + ": cannot be converted to float64");
  *single = a.ndim() == 1;
  if (*single && a.shape(0) == columns) return a.reshape({py::ssize_t{1}, py::ssize_t{columns}});
  if (a.ndim() != 2 || a.shape(1) != columns) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    shape += a.ndim() == 1 ? ",)" : ")";
    throw OptionsError(std::string(what) + ": shape " + shape + ", expected (N, " + std::to_string(columns) +
                       ") or (" + std::to_string(columns) + ",)");
  }
  return a;
}

std::string PathOf(const py::handle& path) {
  try {
    return py::module_::import("os").attr("fspath")(path).cast<std::string>();
  } catch (const py::error_already_set&) {
    throw OptionsError("expected a path (str or os.PathLike), got " +
                       std::string(py::str(path.get_type().attr("__name__"))));
  } catch (const py::cast_error&) {
    throw OptionsError("expected a str path, got bytes");
  }
}

nlohmann::json JsonFromPython(const py::handle& object, const char* what) {
  std::string text;
  try {
    text = py::module_::import("json").attr("dumps")(object).cast<std::string>();
  } catch (const py::error_already_set& e) {
    throw OptionsError(std::string(what) + ": not JSON-serialisable (" + e.what() + ")");
  }
  return nlohmann::json::parse(text);
}

py::object PythonFromJson(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

void BindErrors(py::module_& m) {
  py::tuple error_bases = py::make_tuple(py::handle(PyExc_RuntimeError));
  g_error = NewException(m, "Error", error_bases,
                         "Base class of every error of the starcal library; the message is one line, as the CLI "
                         "prints it.");
  g_input_error = NewException(
      m, "InputError", py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError), py::handle(PyExc_OSError)),
      "Bad input: a missing or malformed file (or frame), '<source>: <problem>'. Also a ValueError and an OSError.");
  g_options_error = NewException(m, "OptionsError", py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError)),
                                 "Invalid options or arguments (dtype, shape, ranges). Also a ValueError.");
  g_domain_error = NewException(m, "DomainError", py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError)),
                                "A value outside a model's domain (non-finite, behind the camera, outside the "
                                "sensor). Also a ValueError.");
  g_solve_error = NewException(m, "SolveError", py::make_tuple(py::handle(g_error)),
                               "A numerical step could not produce a usable result (too few stars or frames).");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(g_input_error, e.what());
    } catch (const OptionsError& e) {
      PyErr_SetString(g_options_error, e.what());
    } catch (const DomainError& e) {
      PyErr_SetString(g_domain_error, e.what());
    } catch (const SolveError& e) {
      PyErr_SetString(g_solve_error, e.what());
    } catch (const Error& e) {
      PyErr_SetString(g_error, e.what());
    }
  });
}

}  // namespace starcal::python

PYBIND11_MODULE(starcal, m) {
  m.doc() =
      "starcal: star-tracker geometric calibration (principal point, focal length, distortion, temperature "
      "terms, attitude accuracy) from images of the real sky.\n\n"
      "Calibration.load(path) applies a calibration.json; detect(image) finds the stars of a 2-D numpy array; "
      "identify(detections, camera) matches them with the catalogue; calibrate(manifest) and run(manifest, out) "
      "calibrate a series of frames. Errors raise starcal.Error subclasses (InputError is also a ValueError and "
      "an OSError; OptionsError and DomainError are ValueErrors). See docs/python.md.";
  m.attr("__version__") = STARCAL_VERSION;
  starcal::python::BindErrors(m);
  starcal::python::BindCalibration(m);
  starcal::python::BindDetect(m);
  starcal::python::BindPipeline(m);
  starcal::python::BindShards(m);
}
