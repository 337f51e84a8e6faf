#pragma once
// Shared helpers of the starcal Python module (pybind11): numpy conversion, JSON <-> Python,
// and the Bind* functions of each part of the module.
#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace starcal::python {

namespace py = pybind11;

// A C-contiguous float64 array of shape (N, columns) from `points` (a sequence or array of
// numbers; one point of shape (columns,) is accepted as N = 1, `*single` set true). Throws
// OptionsError (-> ValueError) naming `what` for any other shape or a non-numeric dtype.
py::array_t<double> PointsArray(const py::handle& points, int columns, const char* what, bool* single);

// The path of a str or os.PathLike; throws OptionsError for anything else.
std::string PathOf(const py::handle& path);

// Python object (dict, list, numbers, strings) -> JSON, through Python's json module; throws
// OptionsError naming `what` when it is not JSON-serialisable.
nlohmann::json JsonFromPython(const py::handle& object, const char* what);
// JSON -> Python (dict, list, float, int, str, bool, None).
py::object PythonFromJson(const nlohmann::json& value);

// Registers the exception classes of the module (starcal.Error and its subclasses) and the
// translation of the library's C++ exceptions to them.
void BindErrors(py::module_& module);
// starcal.Calibration.
void BindCalibration(py::module_& module);
// starcal.read_image, starcal.detect.
void BindDetect(py::module_& module);
// starcal.load_catalog, starcal.identify, starcal.calibrate, starcal.run.
void BindPipeline(py::module_& module);
// starcal.Shard, starcal.shard_step (the joint fit over shards).
void BindShards(py::module_& module);

}  // namespace starcal::python

#include <vector>

#include "starcal/detect/detection.h"
#include "starcal/image/image.h"

namespace starcal::python {

// The detections of a dict of equal-length arrays (x_px, y_px, flux required; snr, fwhm_px,
// sigma_px, flags optional), as starcal.detect returns; throws OptionsError naming `what`.
std::vector<detect::Detection> DetectionsFromPython(const py::handle& detections, const char* what);
// An image of a 2-D numpy array: uint16 and float32 C-contiguous arrays are viewed without a
// copy (the array must outlive the image), uint8 is widened into a copy. Throws OptionsError
// naming `what` for any other dtype, shape or layout. `metadata` (may be None): FITS-style
// keywords (GAIN, SATURATE ...) set on the image.
image::Image ImageFromArray(const py::array& pixels, const py::handle& metadata, const char* what);

}  // namespace starcal::python
