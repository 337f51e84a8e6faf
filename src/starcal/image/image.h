#pragma once
// A single-channel image with an explicit pixel format and its metadata (FITS keywords, TIFF
// tags...). Pixel coordinates per SPEC section 3: (x, y) = (column, row), 0-based, row-major
// storage, row 0 is the first row of the file (top of the image).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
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
    return is_integer() ? static_cast<double>(u16_[i]) : static_cast<double>(f32_[i]);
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
  std::map<std::string, std::string> metadata_;
};

}  // namespace starcal::image
