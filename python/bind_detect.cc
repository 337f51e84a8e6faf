// starcal.read_image and starcal.detect: star detection on numpy arrays.
#include <climits>
#include <cmath>
#include <cstring>

#include "bind_common.h"
#include "starcal/core/error.h"
#include "starcal/detect/detect.h"
#include "starcal/image/image_io.h"

namespace starcal::python {

namespace {

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// The DetectOptions of keyword arguments named like its fields (centroid: 'psf', 'windowed',
// 'moment' as the CLI's --centroid, or 'psf-fit', 'first-moment'). Unknown names are refused.
detect::DetectOptions DetectOptionsFromKwargs(const py::kwargs& kwargs) {
  detect::DetectOptions o;
  for (const auto& [key_handle, value] : kwargs) {
    const std::string key = py::str(key_handle);
    try {
      if (key == "centroid") {
        std::string name = value.cast<std::string>();
        if (name == "psf") name = "psf-fit";
        if (name == "moment") name = "first-moment";
        if (!detect::ParseCentroidMethod(name, &o.centroid))
          throw OptionsError("detect: centroid '" + name + "' is not psf, windowed or moment");
      } else if (key == "background_tile_px") o.background_tile_px = value.cast<int>();
      else if (key == "background_clip_sigma") o.background_clip_sigma = value.cast<double>();
      else if (key == "threshold_sigma") o.threshold_sigma = value.cast<double>();
      else if (key == "min_component_px") o.min_component_px = value.cast<int>();
      else if (key == "max_component_px") o.max_component_px = value.cast<int>();
      else if (key == "fwhm_px" || key == "fwhm_guess_px") o.fwhm_guess_px = value.cast<double>();
      else if (key == "window_radius_px") o.window_radius_px = value.cast<int>();
      else if (key == "centroid_threshold_sigma") o.centroid_threshold_sigma = value.cast<double>();
      else if (key == "gain" || key == "gain_e_per_adu") o.gain_e_per_adu = value.cast<double>();
      else if (key == "saturation_adu") o.saturation_adu = value.cast<double>();
      else if (key == "hot_pixel_neighbour_ratio") o.hot_pixel_neighbour_ratio = value.cast<double>();
      else if (key == "hot_pixel_min_sigma_px") o.hot_pixel_min_sigma_px = value.cast<double>();
      else if (key == "cosmic_max_width_px") o.cosmic_max_width_px = value.cast<double>();
      else if (key == "min_snr") o.min_snr = value.cast<double>();
      else if (key == "close_pair_px") o.close_pair_px = value.cast<double>();
      else if (key == "max_axis_ratio") o.max_axis_ratio = value.cast<double>();
      else if (key == "min_stars_usable") o.min_stars_usable = value.cast<int>();
      else if (key == "max_saturated_fraction") o.max_saturated_fraction = value.cast<double>();
      else if (key == "max_stars") o.max_stars = value.cast<int>();
      else throw OptionsError("detect: unknown option '" + key + "'");
    } catch (const py::cast_error&) {
      throw OptionsError("detect: option '" + key + "' has the wrong type (" +
                         std::string(py::str(value.get_type().attr("__name__"))) + ")");
    }
  }
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError("detect: " + why);
  return o;
}

py::dict DetectionsToPython(const std::vector<detect::Detection>& dets) {
  const py::ssize_t n = static_cast<py::ssize_t>(dets.size());
  py::array_t<double> x(n), y(n), flux(n), snr(n), fwhm(n), sigma(n);
  py::array_t<uint32_t> flags(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const detect::Detection& d = dets[i];
    x.mutable_at(i) = d.x_px, y.mutable_at(i) = d.y_px, flux.mutable_at(i) = d.flux, snr.mutable_at(i) = d.snr;
    fwhm.mutable_at(i) = d.fwhm_px, sigma.mutable_at(i) = d.sigma_px, flags.mutable_at(i) = d.flags;
  }
  py::dict out;
  out["x_px"] = x, out["y_px"] = y, out["flux"] = flux, out["snr"] = snr;
  out["fwhm_px"] = fwhm, out["sigma_px"] = sigma, out["flags"] = flags;
  return out;
}

py::dict SummaryToPython(const detect::DetectSummary& s) {
  py::dict d;
  d["width_px"] = s.width_px, d["height_px"] = s.height_px;
  d["background_median_adu"] = s.background_median_adu, d["noise_median_adu"] = s.noise_median_adu;
  d["saturated_fraction"] = s.saturated_fraction, d["components"] = s.components, d["too_large"] = s.too_large;
  d["hot_pixels"] = s.hot_pixels, d["low_snr"] = s.low_snr, d["stars"] = s.stars, d["saturated"] = s.saturated;
  d["edge"] = s.edge, d["blended"] = s.blended, d["elongated"] = s.elongated;
  d["gain_e_per_adu"] = s.gain_e_per_adu, d["gain_sigma_e_per_adu"] = s.gain_sigma_e_per_adu;
  d["gain_source"] = detect::GainSourceName(s.gain_source), d["gain_reason"] = s.gain_reason;
  d["usable"] = s.usable, d["reason"] = s.reason;
  d["masked_pixels"] = s.masked_pixels, d["non_finite_pixels"] = s.non_finite_pixels;
  d["masked_pixel_stars"] = s.masked_pixel_stars;
  return d;
}

// A bad-pixel mask from a 2-D array of the image's shape (any numeric or bool dtype), non-zero
// where a pixel is bad; None gives an empty mask.
image::PixelMask MaskFromArray(const py::object& mask, int width, int height) {
  if (mask.is_none()) return image::PixelMask();
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(mask);
  if (!a) throw OptionsError("mask: expected a 2-D numpy array");
  if (a.ndim() != 2 || a.shape(0) != height || a.shape(1) != width)
    throw OptionsError("mask: shape " + ShapeText(a) + ", the image's (" + std::to_string(height) + ", " +
                       std::to_string(width) + ")");
  image::PixelMask out(width, height);
  const double* v = a.data();
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (v[static_cast<size_t>(y) * width + x] != 0.0) out.Set(x, y);
  return out;
}

}  // namespace

image::Image ImageFromArray(const py::array& pixels, const py::handle& metadata, const char* what) {
  const std::string name = what;
  if (pixels.ndim() != 2)
    throw OptionsError(name + ": a " + std::to_string(pixels.ndim()) + "-D array of shape " + ShapeText(pixels) +
                       "; expected a 2-D (rows, columns) array of one channel");
  if (pixels.shape(0) > INT_MAX || pixels.shape(1) > INT_MAX) throw OptionsError(name + ": too large");
  const int height = static_cast<int>(pixels.shape(0)), width = static_cast<int>(pixels.shape(1));
  py::dtype dtype = pixels.dtype();
  const bool native = dtype.byteorder() != '>' && dtype.byteorder() != '!';
  const bool is_u8 = dtype.is(py::dtype::of<uint8_t>());
  const bool is_u16 = native && dtype.kind() == 'u' && dtype.itemsize() == 2;
  const bool is_f32 = native && dtype.kind() == 'f' && dtype.itemsize() == 4;
  if (!is_u8 && !is_u16 && !is_f32)
    throw OptionsError(name + ": dtype " + std::string(py::str(dtype)) +
                       " is not supported (uint8, uint16 or float32, native byte order)");
  if (!(pixels.flags() & py::array::c_style))
    throw OptionsError(name + ": not C-contiguous (strides " + std::to_string(pixels.strides(0)) + ", " +
                       std::to_string(pixels.strides(1)) + " bytes); pass numpy.ascontiguousarray(image)");
  if (reinterpret_cast<uintptr_t>(pixels.data()) % dtype.itemsize() != 0)
    throw OptionsError(name + ": pixels not aligned to their size; pass a copy (image.copy())");
  image::Image img;
  if (is_u16) {
    img = image::Image::View(static_cast<const uint16_t*>(pixels.data()), width, height, image::PixelFormat::kUint16);
  } else if (is_f32) {
    img = image::Image::View(static_cast<const float*>(pixels.data()), width, height);
  } else {  // uint8: widened to the u16 storage of kUint8 images
    img = image::Image(width, height, image::PixelFormat::kUint8);
    const uint8_t* src = static_cast<const uint8_t*>(pixels.data());
    for (int y = 0; y < height; ++y) {
      uint16_t* row = img.u16_row(y);
      for (int x = 0; x < width; ++x) row[x] = src[static_cast<size_t>(y) * width + x];
    }
  }
  if (!metadata.is_none()) {
    for (const auto& [key, value] : metadata.cast<py::dict>())
      img.metadata()[py::str(key).cast<std::string>()] = py::str(value).cast<std::string>();
  }
  return img;
}

std::vector<detect::Detection> DetectionsFromPython(const py::handle& detections, const char* what) {
  const std::string name = what;
  if (!py::isinstance<py::dict>(detections))
    throw OptionsError(name + ": expected a dict of arrays (x_px, y_px, ...) as starcal.detect returns");
  const py::dict d = detections.cast<py::dict>();
  for (const char* key : {"x_px", "y_px", "flux"})
    if (!d.contains(key)) throw OptionsError(name + ": no '" + key + "' array");
  std::map<std::string, py::array_t<double>> columns;
  py::ssize_t n = -1;
  for (const char* key : {"x_px", "y_px", "flux", "snr", "fwhm_px", "sigma_px", "flags"}) {
    if (!d.contains(key)) continue;
    const std::string column = name + "['" + key + "']";
    py::array raw = py::array::ensure(d[key]);
    if (!raw || raw.ndim() != 1) throw OptionsError(column + ": expected a 1-D array");
    bool single = false;
    py::array_t<double> a = PointsArray(raw.reshape({raw.shape(0), py::ssize_t{1}}), 1, column.c_str(), &single);
    if (n >= 0 && a.shape(0) != n)
      throw OptionsError(name + ": '" + key + "' has " + std::to_string(a.shape(0)) + " values, 'x_px' " +
                         std::to_string(n));
    n = a.shape(0);
    columns[key] = a;
  }
  std::vector<detect::Detection> out(static_cast<size_t>(n));
  for (py::ssize_t i = 0; i < n; ++i) {
    detect::Detection& det = out[i];
    det.x_px = columns["x_px"].at(i, 0);
    det.y_px = columns["y_px"].at(i, 0);
    if (!std::isfinite(det.x_px) || !std::isfinite(det.y_px))
      throw OptionsError(name + ": star " + std::to_string(i) + " has a non-finite position");
    det.flux = columns["flux"].at(i, 0);
    if (columns.count("snr")) det.snr = columns["snr"].at(i, 0);
    if (columns.count("fwhm_px")) det.fwhm_px = columns["fwhm_px"].at(i, 0);
    if (columns.count("sigma_px")) det.sigma_px = columns["sigma_px"].at(i, 0);
    if (columns.count("flags")) {
      const double f = columns["flags"].at(i, 0);
      if (!(f >= 0 && f <= 4294967295.0 && f == std::floor(f)))
        throw OptionsError(name + ": star " + std::to_string(i) + ": flags must be a non-negative whole number");
      det.flags = static_cast<uint32_t>(f);
    }
  }
  return out;
}

void BindDetect(py::module_& m) {
  m.def(
      "read_image",
      [](const py::object& path_object) {
        const std::string path = PathOf(path_object);
        image::Image img;
        {
          py::gil_scoped_release release;
          img = image::ReadImage(path);
        }
        const py::ssize_t h = img.height_px(), w = img.width_px();
        py::array pixels;
        if (img.format() == image::PixelFormat::kFloat32) {
          py::array_t<float> a({h, w});
          for (int y = 0; y < h; ++y) std::memcpy(a.mutable_data(y, 0), img.f32_row(y), w * sizeof(float));
          pixels = a;
        } else if (img.format() == image::PixelFormat::kUint16) {
          py::array_t<uint16_t> a({h, w});
          for (int y = 0; y < h; ++y) std::memcpy(a.mutable_data(y, 0), img.u16_row(y), w * sizeof(uint16_t));
          pixels = a;
        } else {
          py::array_t<uint8_t> a({h, w});
          for (int y = 0; y < h; ++y) {
            const uint16_t* row = img.u16_row(y);
            uint8_t* dst = a.mutable_data(y, 0);
            for (int x = 0; x < w; ++x) dst[x] = static_cast<uint8_t>(row[x]);
          }
          pixels = a;
        }
        py::dict metadata;
        for (const auto& [k, v] : img.metadata()) metadata[py::str(k)] = v;
        return py::make_tuple(pixels, metadata);
      },
      py::arg("path"),
      "Reads an image file (FITS, TIFF, PNG, JPEG) with starcal's readers, as the CLI reads frames: returns "
      "(pixels, metadata), pixels a 2-D array (rows, columns) of dtype uint8, uint16 or float32 (FITS scaled or "
      "floating data, colour averaged to grey), metadata a dict of the file's keywords (GAIN, SATURATE ...). "
      "Raises InputError (an OSError) for a missing or unreadable file.");
  m.def(
      "detect",
      [](const py::object& image, const py::object& metadata, bool summary, const py::object& mask,
         const py::kwargs& kwargs) -> py::object {
        if (!py::isinstance<py::array>(image))
          throw OptionsError("image: expected a 2-D numpy array, got " +
                             std::string(py::str(image.get_type().attr("__name__"))));
        const py::array pixels = py::reinterpret_borrow<py::array>(image);  // kept alive: the view's pixels
        const detect::DetectOptions options = DetectOptionsFromKwargs(kwargs);
        const image::Image img = ImageFromArray(pixels, metadata, "image");
        const image::PixelMask bad_pixels = MaskFromArray(mask, img.width_px(), img.height_px());
        std::vector<detect::Detection> dets;
        detect::DetectSummary s;
        {
          py::gil_scoped_release release;
          dets = detect::DetectStars(img, options, &s, &bad_pixels);
        }
        py::dict out = DetectionsToPython(dets);
        if (summary) return py::make_tuple(out, SummaryToPython(s));
        return std::move(out);
      },
      py::arg("image"), py::kw_only(), py::arg("metadata") = py::none(), py::arg("summary") = false,
      py::arg("mask") = py::none(),
      "Finds and centroids the stars of a 2-D image array (rows, columns) of dtype uint16 or float32 (viewed "
      "without a copy when C-contiguous) or uint8 (widened into a copy), as `starcal detect` does on a frame. "
      "Returns a dict of equal-length numpy arrays x_px, y_px (column, row; 0-based, pixel centres at "
      "integers), flux (ADU), snr, fwhm_px, sigma_px (1-sigma per axis), flags (uint32: 1 saturated, 2 edge, "
      "4 blended, 8 hot pixel, 16 elongated, 32 not star, 64 outlier masked, 128 masked pixel in the window), sorted by decreasing flux; with summary=True a tuple (that dict, "
      "a dict of the frame's counts, background, and whether it is usable, with the reason). metadata: the "
      "file keywords of read_image (GAIN and SATURATE are used unless gain/saturation_adu are given). mask: an "
      "optional 2-D array of the image's shape, non-zero where a pixel is bad (as camera.bad_pixel_mask): such "
      "pixels, and NaN/Inf pixels of float32 data, never enter a centroid. Options "
      "(keywords): centroid ('psf', 'windowed', 'moment'), threshold_sigma, fwhm_px, gain (e/ADU), min_snr, "
      "max_stars, and the other fields of detect::DetectOptions by name (background_tile_px, "
      "background_clip_sigma, min_component_px, max_component_px, window_radius_px, centroid_threshold_sigma, "
      "saturation_adu, hot_pixel_neighbour_ratio, hot_pixel_min_sigma_px, cosmic_max_width_px, close_pair_px, "
      "max_axis_ratio, min_stars_usable, max_saturated_fraction). The GIL is released during detection; do "
      "not modify the array meanwhile. Raises OptionsError (a ValueError) for another dtype, shape, a "
      "non-contiguous array or an unknown or invalid option.");
}

}  // namespace starcal::python
