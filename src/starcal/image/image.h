#pragma once
// A single-channel image with an explicit pixel format and its metadata (FITS keywords, TIFF
// tags...). Pixel coordinates per SPEC section 3: (x, y) = (column, row), 0-based, row-major
// storage, row 0 is the first row of the file (top of the image).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace starcal::image {

namespace detail {
// Pixel storage: blocks of 4 MB and more are 2 MB aligned and marked for transparent huge pages
// (madvise), so that filling a 40 MB frame takes ~20 page faults instead of ~10,000 (in this VM
// a 4 kB fault costs ~24 us: ~0.25 s per frame). Smaller blocks come from malloc.
void* AllocatePixelBlock(size_t bytes);
void FreePixelBlock(void* block) noexcept;
template <class T>
struct PixelAllocator {
  using value_type = T;
  PixelAllocator() = default;
  template <class U>
  PixelAllocator(const PixelAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(AllocatePixelBlock(n * sizeof(T))); }
  void deallocate(T* p, size_t) noexcept { FreePixelBlock(p); }
  // resize() default-initialises (pixels not set: Image::Uninitialised); assign(n, v) sets them.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const PixelAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const PixelAllocator<U>&) const { return false; }
};
}  // namespace detail

// How the pixel values are stored. Integer formats keep the exact values read from the file
// (8-bit data is widened to uint16 storage, never 16-bit data narrowed to 8); everything
// else (FITS BITPIX 32/-32/-64, scaled data, colour averaged to grey) is stored as float.
enum class PixelFormat {
  kUint8,    // stored as uint16, values 0..255
  kUint16,   // stored as uint16, values 0..65535
  kFloat32,  // stored as float
};

// "uint8", "uint16", "float32".
const char* PixelFormatName(PixelFormat format);

class Image {
 public:
  Image() = default;
  // A zero-filled image; throws OptionsError unless width_px, height_px > 0.
  Image(int width_px, int height_px, PixelFormat format);
  // An image whose pixel values are not set (for a reader that writes every pixel: no zero fill
  // of memory it overwrites); same checks as the constructor.
  static Image Uninitialised(int width_px, int height_px, PixelFormat format);
  // A read-only view of pixels the caller owns and keeps alive while the view is used (e.g. a
  // C-contiguous numpy array): row-major, width_px values per row, no copy. format kUint16 for
  // u16 data (kUint8 for u16 data holding 0..255), kFloat32 for f32 data. The mutable row
  // accessors and set() throw Error on a view. Throws OptionsError unless the sizes are positive.
  static Image View(const uint16_t* pixels, int width_px, int height_px, PixelFormat format);
  static Image View(const float* pixels, int width_px, int height_px);
  // True for a view of external pixels (View), false for an image owning its pixels.
  bool is_view() const { return view_u16_ != nullptr || view_f32_ != nullptr; }

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  PixelFormat format() const { return format_; }
  bool empty() const { return width_px_ == 0 || height_px_ == 0; }
  // True for kUint8 and kUint16 (pixels live in u16 storage).
  bool is_integer() const { return format_ != PixelFormat::kFloat32; }

  // Row pointers into the storage of the matching kind; calling the wrong kind throws Error.
  const uint16_t* u16_row(int y) const;
  uint16_t* u16_row(int y);
  const float* f32_row(int y) const;
  float* f32_row(int y);

  // Pixel value (ADU) at column x, row y, whatever the storage; no bounds check beyond assert.
  double at(int x, int y) const {
    const size_t i = static_cast<size_t>(y) * width_px_ + x;
    if (is_integer()) return static_cast<double>(view_u16_ ? view_u16_[i] : u16_[i]);
    return static_cast<double>(view_f32_ ? view_f32_[i] : f32_[i]);
  }
  // Sets the pixel at (x, y); integer formats round and clamp to the format's range.
  void set(int x, int y, double value_adu);

  // Largest value the sensor/file can hold (ADU): the SATURATE keyword when present, else
  // 255 / 65535 for integer formats and +infinity for float data.
  double saturation_adu() const;

  // Metadata, keys upper-case (FITS keyword names; TIFF/PNG/JPEG readers add FORMAT, BITPIX,
  // and what their tags give). Values are the raw text (FITS strings without quotes).
  std::map<std::string, std::string>& metadata() { return metadata_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  // Metadata value parsed as a number, if present and numeric.
  std::optional<double> MetadataNumber(const std::string& key) const;
  // Metadata value as text, if present.
  std::optional<std::string> MetadataText(const std::string& key) const;

 private:
  int width_px_ = 0;
  int height_px_ = 0;
  PixelFormat format_ = PixelFormat::kUint16;
  std::vector<uint16_t, detail::PixelAllocator<uint16_t>> u16_;
  std::vector<float, detail::PixelAllocator<float>> f32_;
  const uint16_t* view_u16_ = nullptr;  // external pixels of a View (u16_ then empty)
  const float* view_f32_ = nullptr;     // external pixels of a View (f32_ then empty)
  std::map<std::string, std::string> metadata_;
};

}  // namespace starcal::image
