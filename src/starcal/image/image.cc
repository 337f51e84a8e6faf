#include "starcal/image/image.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include <sys/mman.h>

#include "starcal/core/error.h"
#include "starcal/image/image_budget.h"

namespace starcal::image {

namespace detail {

void* AllocatePixelBlock(size_t bytes) {
  constexpr size_t kHugePage = size_t{2} << 20;
  void* block = nullptr;
  if (bytes >= 2 * kHugePage) {
    const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    if (posix_memalign(&block, kHugePage, rounded) != 0) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(block, rounded, MADV_HUGEPAGE);  // a hint: without THP the pages are just 4 kB
#endif
    return block;
  }
  block = std::malloc(bytes == 0 ? 1 : bytes);
  if (block == nullptr) throw std::bad_alloc();
  return block;
}

void FreePixelBlock(void* block) noexcept { std::free(block); }

}  // namespace detail

const char* PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kUint8: return "uint8";
    case PixelFormat::kUint16: return "uint16";
    case PixelFormat::kFloat32: return "float32";
  }
  return "unknown";
}

void CheckImageBudget(const std::string& source, long long width_px, long long height_px,
                      long long bytes_per_pixel) {
  const std::string size = std::to_string(width_px) + " x " + std::to_string(height_px) + " px";
  if (width_px <= 0 || height_px <= 0) throw InputError(source, "zero-size image (" + size + ")");
  // Compared without overflow: each side is at most kMaxImagePixels when the product is.
  if (width_px > kMaxImagePixels || height_px > kMaxImagePixels || width_px * height_px > kMaxImagePixels)
    throw InputError(source, "image of " + size + " is larger than the " + std::to_string(kMaxImagePixels >> 20) +
                                 " Mpx starcal reads (memory budget of one image)");
  const long long bytes = width_px * height_px * bytes_per_pixel;
  if (bytes > kMaxImageBytes)
    throw InputError(source, "image of " + size + " needs " + std::to_string(bytes >> 20) + " MiB to decode, more than the " +
                                 std::to_string(kMaxImageBytes >> 20) + " MiB budget of one image");
}

namespace {
// Pixel count of an owning image; throws OptionsError for a size that is not positive or over budget.
size_t CheckedPixelCount(int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0) {
    throw OptionsError("Image: size must be positive, got " + std::to_string(width_px) + " x " +
                       std::to_string(height_px));
  }
  const size_t n = static_cast<size_t>(width_px) * static_cast<size_t>(height_px);
  if (static_cast<long long>(n) > kMaxImagePixels)
    throw OptionsError("Image: " + std::to_string(width_px) + " x " + std::to_string(height_px) +
                       " px is more than the " + std::to_string(kMaxImagePixels >> 20) + " Mpx budget of one image");
  return n;
}
}  // namespace

Image::Image(int width_px, int height_px, PixelFormat format)
    : width_px_(width_px), height_px_(height_px), format_(format) {
  const size_t n = CheckedPixelCount(width_px, height_px);
  if (is_integer()) {
    u16_.assign(n, 0);
  } else {
    f32_.assign(n, 0.0f);
  }
}

Image Image::Uninitialised(int width_px, int height_px, PixelFormat format) {
  const size_t n = CheckedPixelCount(width_px, height_px);
  Image image;
  image.width_px_ = width_px;
  image.height_px_ = height_px;
  image.format_ = format;
  if (image.is_integer()) {
    image.u16_.resize(n);  // default-initialised: PixelAllocator::construct(p) sets nothing
  } else {
    image.f32_.resize(n);
  }
  return image;
}

namespace {
void CheckViewSize(int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0)
    throw OptionsError("Image: size must be positive, got " + std::to_string(width_px) + " x " +
                       std::to_string(height_px));
}
}  // namespace

Image Image::View(const uint16_t* pixels, int width_px, int height_px, PixelFormat format) {
  CheckViewSize(width_px, height_px);
  if (format == PixelFormat::kFloat32) throw OptionsError("Image::View: u16 pixels cannot be float32");
  if (pixels == nullptr) throw OptionsError("Image::View: no pixels");
  Image view;
  view.width_px_ = width_px;
  view.height_px_ = height_px;
  view.format_ = format;
  view.view_u16_ = pixels;
  return view;
}

Image Image::View(const float* pixels, int width_px, int height_px) {
  CheckViewSize(width_px, height_px);
  if (pixels == nullptr) throw OptionsError("Image::View: no pixels");
  Image view;
  view.width_px_ = width_px;
  view.height_px_ = height_px;
  view.format_ = PixelFormat::kFloat32;
  view.view_f32_ = pixels;
  return view;
}

const uint16_t* Image::u16_row(int y) const {
  if (!is_integer()) throw Error("Image: u16_row() on a float image");
  return (view_u16_ ? view_u16_ : u16_.data()) + static_cast<size_t>(y) * width_px_;
}
uint16_t* Image::u16_row(int y) {
  if (!is_integer()) throw Error("Image: u16_row() on a float image");
  if (is_view()) throw Error("Image: a view is read-only");
  return u16_.data() + static_cast<size_t>(y) * width_px_;
}
const float* Image::f32_row(int y) const {
  if (is_integer()) throw Error("Image: f32_row() on an integer image");
  return (view_f32_ ? view_f32_ : f32_.data()) + static_cast<size_t>(y) * width_px_;
}
float* Image::f32_row(int y) {
  if (is_integer()) throw Error("Image: f32_row() on an integer image");
  if (is_view()) throw Error("Image: a view is read-only");
  return f32_.data() + static_cast<size_t>(y) * width_px_;
}

void Image::set(int x, int y, double value_adu) {
  if (is_view()) throw Error("Image: a view is read-only");
  const size_t i = static_cast<size_t>(y) * width_px_ + x;
  if (is_integer()) {
    const double top = format_ == PixelFormat::kUint8 ? 255.0 : 65535.0;
    double v = std::round(value_adu);
    if (!(v >= 0.0)) v = 0.0;  // also catches NaN
    if (v > top) v = top;
    u16_[i] = static_cast<uint16_t>(v);
  } else {
    f32_[i] = static_cast<float>(value_adu);
  }
}

double Image::saturation_adu() const {
  if (auto saturate = MetadataNumber("SATURATE")) return *saturate;
  switch (format_) {
    case PixelFormat::kUint8: return 255.0;
    case PixelFormat::kUint16: return 65535.0;
    case PixelFormat::kFloat32: return std::numeric_limits<double>::infinity();
  }
  return std::numeric_limits<double>::infinity();
}

std::optional<double> Image::MetadataNumber(const std::string& key) const {
  auto it = metadata_.find(key);
  if (it == metadata_.end()) return std::nullopt;
  const char* begin = it->second.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (end == begin) return std::nullopt;
  while (*end == ' ') ++end;
  if (*end != '\0' || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::string> Image::MetadataText(const std::string& key) const {
  auto it = metadata_.find(key);
  if (it == metadata_.end()) return std::nullopt;
  return it->second;
}

}  // namespace starcal::image
