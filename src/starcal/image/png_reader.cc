// PNG reading through libpng; libpng errors longjmp back here and become InputError.
#include <png.h>

#include <csetjmp>
#include <cstring>
#include <string>
#include <vector>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/image/colour.h"
#include "starcal/image/image_io.h"
#include "starcal/image/reader_checks.h"

namespace starcal::image {
namespace {

struct PngSource {
  const std::string* bytes = nullptr;
  size_t offset = 0;
  char error[256] = {};
};

void PngRead(png_structp png, png_bytep out, png_size_t length) {
  auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (source->offset + length > source->bytes->size()) png_error(png, "unexpected end of file (truncated)");
  std::memcpy(out, source->bytes->data() + source->offset, length);
  source->offset += length;
}

void PngError(png_structp png, png_const_charp message) {
  auto* source = static_cast<PngSource*>(png_get_error_ptr(png));
  std::strncpy(source->error, message, sizeof(source->error) - 1);
  png_longjmp(png, 1);
}

void PngWarning(png_structp, png_const_charp) {}

}  // namespace

Image ReadPng(const std::string& path, const ReadOptions& options) {
  const std::string bytes = ReadFile(path);
  PngSource source;
  source.bytes = &bytes;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &source, PngError, PngWarning);
  if (png == nullptr) throw Error(path + ": cannot initialise libpng");
  png_infop info = png_create_info_struct(png);
  // Objects with destructors live outside the setjmp region's reach: they are created before
  // setjmp and only resized after it; a longjmp lands in this frame, never skipping frames.
  Image image;
  std::vector<uint8_t> pixels;
  std::vector<png_bytep> rows;
  std::string problem;
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw Error(path + ": cannot initialise libpng");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(path, std::string("corrupt PNG: ") + source.error);
  }
  png_set_read_fn(png, &source, PngRead);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
  const int bit_depth = png_get_bit_depth(png, info);
  const int color_type = png_get_color_type(png, info);
  if (width == 0 || height == 0) problem = "zero-size image";
  else if (bit_depth != 8 && bit_depth != 16) problem = "unsupported PNG bit depth " + std::to_string(bit_depth) + " (need 8 or 16)";
  if (problem.empty()) {
    // Before any pixel is inflated: the Image plus libpng's whole-image buffer (up to 4 samples).
    const bool grey_input = color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA;
    const long long buffer_bytes = (color_type == PNG_COLOR_TYPE_PALETTE ? 3 : png_get_channels(png, info)) * (bit_depth / 8);
    try {
      internal::CheckImageSize(path, width, height, grey_input ? PixelFormat::kUint16 : ColourReadFormat(bit_depth, options.channel),
                               buffer_bytes);
    } catch (const InputError& e) {
      problem = e.problem();
    }
  }
  if (!problem.empty()) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(path, problem);
  }
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  const size_t row_bytes = png_get_rowbytes(png, info);
  const bool grey = color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA;
  const int channel = ChannelIndex(options.channel);  // -1: the sum
  const PixelFormat format = !grey                ? ColourReadFormat(bit_depth, options.channel)
                             : bit_depth == 8 ? PixelFormat::kUint8
                                              : PixelFormat::kUint16;
  image = Image(static_cast<int>(width), static_cast<int>(height), format);
  pixels.resize(row_bytes * height);
  rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = pixels.data() + y * row_bytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);

  const int bytes_per_sample = bit_depth / 8;
  const unsigned top_code = bit_depth == 8 ? 255u : 65535u;
  bool all_equal = true;
  for (png_uint_32 y = 0; y < height; ++y) {
    const uint8_t* row = rows[y];
    for (png_uint_32 x = 0; x < width; ++x) {
      auto sample = [&](int c) -> unsigned {
        const uint8_t* p = row + (static_cast<size_t>(x) * channels + c) * bytes_per_sample;
        return bytes_per_sample == 1 ? p[0] : (static_cast<unsigned>(p[0]) << 8) | p[1];  // PNG is big-endian
      };
      if (grey) {  // sample 1 of grey + alpha is the alpha
        image.u16_row(y)[x] = static_cast<uint16_t>(sample(0));
      } else if (channel >= 0) {  // sample 3 of RGBA is the alpha, never read
        image.u16_row(y)[x] = static_cast<uint16_t>(sample(channel));
      } else {
        image.f32_row(y)[x] = CombineRgb(sample(0), sample(1), sample(2), top_code, &all_equal);
      }
    }
  }
  image.metadata()["FORMAT"] = "png";
  image.metadata()["BITPIX"] = std::to_string(bit_depth);
  if (!grey) FinishColourImage(bit_depth, all_equal, options.channel, &image);
  else NoteGreyChannel(options.channel, &image);
  return image;
}

}  // namespace starcal::image
