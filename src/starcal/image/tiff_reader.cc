// TIFF reading through libtiff (strips and tiles, 8/16-bit unsigned).
#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"
#include "starcal/image/colour.h"
#include "starcal/image/image_io.h"
#include "starcal/image/reader_checks.h"

namespace starcal::image {
namespace {

// libtiff reports through global handlers; the last error message is kept per thread.
thread_local std::string tiff_last_error;

void TiffErrorHandler(const char* module, const char* format, va_list args) {
  char buffer[512];
  std::vsnprintf(buffer, sizeof(buffer), format, args);
  tiff_last_error = buffer;
}

void TiffIgnoreWarning(const char*, const char*, va_list) {}

struct TiffCloser {
  void operator()(TIFF* tiff) const { TIFFClose(tiff); }
};

// Copies one decoded block (strip or tile) of `block_w` x `block_h` pixels at (x0, y0);
// colour: sample `channel` (0..2), or the sum when -1 (sample 3 of RGBA, the alpha, is never read).
void CopyBlock(const std::vector<uint8_t>& block, int block_w, int block_h, int x0, int y0,
               int bits, int samples, int channel, Image* image, bool* all_equal) {
  const int width = image->width_px(), height = image->height_px();
  const size_t bytes_per_sample = bits / 8;
  for (int by = 0; by < block_h && y0 + by < height; ++by) {
    for (int bx = 0; bx < block_w && x0 + bx < width; ++bx) {
      const size_t base = (static_cast<size_t>(by) * block_w + bx) * samples * bytes_per_sample;
      auto sample = [&](int s) -> double {
        const size_t i = base + s * bytes_per_sample;
        if (bits == 8) return block[i];
        uint16_t v;
        std::memcpy(&v, &block[i], 2);  // libtiff delivers native byte order
        return v;
      };
      const int x = x0 + bx, y = y0 + by;
      if (samples == 1) {
        image->u16_row(y)[x] = static_cast<uint16_t>(sample(0));
      } else if (channel >= 0) {
        image->u16_row(y)[x] = static_cast<uint16_t>(sample(channel));
      } else {
        image->f32_row(y)[x] = CombineRgb(static_cast<unsigned>(sample(0)), static_cast<unsigned>(sample(1)),
                                          static_cast<unsigned>(sample(2)), bits == 8 ? 255u : 65535u, all_equal);
      }
    }
  }
}

void AddTagText(TIFF* tiff, uint32_t tag, const char* key, Image* image) {
  char* text = nullptr;
  if (TIFFGetField(tiff, tag, &text) == 1 && text != nullptr) image->metadata()[key] = text;
}

}  // namespace

Image ReadTiff(const std::string& path, const ReadOptions& options) {
  CheckInputFile(path);
  TIFFSetWarningHandler(TiffIgnoreWarning);
  TIFFSetErrorHandler(TiffErrorHandler);
  tiff_last_error.clear();
  std::unique_ptr<TIFF, TiffCloser> tiff(TIFFOpen(path.c_str(), "r"));
  auto fail = [&path](const std::string& what) -> InputError {
    return InputError(path, what + (tiff_last_error.empty() ? "" : ": " + tiff_last_error));
  };
  if (!tiff) throw fail("cannot open TIFF file");
  uint32_t width = 0, height = 0;
  uint16_t bits = 0, samples = 1, sample_format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  uint16_t photometric = PHOTOMETRIC_MINISBLACK;
  TIFFGetField(tiff.get(), TIFFTAG_IMAGEWIDTH, &width);
  TIFFGetField(tiff.get(), TIFFTAG_IMAGELENGTH, &height);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLESPERPIXEL, &samples);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLEFORMAT, &sample_format);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_PHOTOMETRIC, &photometric);
  if (bits != 8 && bits != 16) throw InputError(path, "unsupported TIFF bit depth " + std::to_string(bits) + " (need 8 or 16)");
  if (sample_format != SAMPLEFORMAT_UINT) throw InputError(path, "unsupported TIFF sample format " + std::to_string(sample_format) + " (need unsigned integer)");
  if (samples != 1 && samples != 3 && samples != 4) throw InputError(path, "unsupported TIFF samples per pixel " + std::to_string(samples));
  if (samples > 1 && planar != PLANARCONFIG_CONTIG) throw InputError(path, "unsupported TIFF planar configuration (separate planes)");
  if (samples == 1 && photometric != PHOTOMETRIC_MINISBLACK) {
    throw InputError(path, "unsupported TIFF photometric interpretation " + std::to_string(photometric) + " (need min-is-black grey)");
  }
  const int channel = ChannelIndex(options.channel);  // -1: the sum
  const PixelFormat format = samples > 1  ? ColourReadFormat(bits, options.channel)
                             : bits == 8 ? PixelFormat::kUint8
                                         : PixelFormat::kUint16;
  // The decoding buffer is one strip or tile: at most the whole image's samples.
  internal::CheckImageSize(path, width, height, format, static_cast<long long>(samples) * (bits / 8));
  uint16_t compression = COMPRESSION_NONE;
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_COMPRESSION, &compression);
  if (compression == COMPRESSION_NONE) {  // uncompressed samples must be in the file
    const uint64_t needed = static_cast<uint64_t>(width) * height * samples * (bits / 8);
    const uint64_t file_size = CheckInputFile(path);
    if (file_size < needed)
      throw InputError(path, "truncated TIFF file: " + std::to_string(file_size) + " bytes, the uncompressed " +
                                 std::to_string(width) + " x " + std::to_string(height) + " px image needs " +
                                 std::to_string(needed));
  }
  Image image(static_cast<int>(width), static_cast<int>(height), format);
  bool all_equal = true;  // colour: every pixel R = G = B so far (image/colour.h)
  if (TIFFIsTiled(tiff.get())) {
    uint32_t tile_w = 0, tile_h = 0;
    TIFFGetField(tiff.get(), TIFFTAG_TILEWIDTH, &tile_w);
    TIFFGetField(tiff.get(), TIFFTAG_TILELENGTH, &tile_h);
    if (tile_w == 0 || tile_h == 0) throw InputError(path, "TIFF tile size is zero");
    std::vector<uint8_t> block(TIFFTileSize(tiff.get()));
    const size_t needed = static_cast<size_t>(tile_w) * tile_h * samples * (bits / 8);
    if (block.size() < needed) throw InputError(path, "inconsistent TIFF tile size");
    for (uint32_t y = 0; y < height; y += tile_h) {
      for (uint32_t x = 0; x < width; x += tile_w) {
        const ttile_t index = TIFFComputeTile(tiff.get(), x, y, 0, 0);
        if (TIFFReadEncodedTile(tiff.get(), index, block.data(), block.size()) < 0) {
          throw fail("cannot decode TIFF tile (truncated or corrupt?)");
        }
        CopyBlock(block, tile_w, tile_h, x, y, bits, samples, channel, &image, &all_equal);
      }
    }
  } else {
    uint32_t rows_per_strip = height;
    TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
    if (rows_per_strip == 0 || rows_per_strip > height) rows_per_strip = height;
    std::vector<uint8_t> block(static_cast<size_t>(width) * rows_per_strip * samples * (bits / 8));
    const tstrip_t strips = TIFFNumberOfStrips(tiff.get());
    for (uint32_t y = 0; y < height; y += rows_per_strip) {
      const tstrip_t index = TIFFComputeStrip(tiff.get(), y, 0);
      if (index >= strips) throw InputError(path, "TIFF has too few strips");
      const uint32_t rows = std::min(rows_per_strip, height - y);
      const tmsize_t expected = static_cast<tmsize_t>(width) * rows * samples * (bits / 8);
      const tmsize_t got = TIFFReadEncodedStrip(tiff.get(), index, block.data(), expected);
      if (got < expected) throw fail("cannot decode TIFF strip " + std::to_string(index) + " (truncated or corrupt?)");
      CopyBlock(block, width, rows, 0, y, bits, samples, channel, &image, &all_equal);
    }
  }
  image.metadata()["FORMAT"] = "tiff";
  image.metadata()["BITPIX"] = std::to_string(bits);
  AddTagText(tiff.get(), TIFFTAG_DATETIME, "DATETIME", &image);
  AddTagText(tiff.get(), TIFFTAG_IMAGEDESCRIPTION, "IMAGEDESCRIPTION", &image);
  AddTagText(tiff.get(), TIFFTAG_SOFTWARE, "SOFTWARE", &image);
  AddTagText(tiff.get(), TIFFTAG_MAKE, "MAKE", &image);
  AddTagText(tiff.get(), TIFFTAG_MODEL, "MODEL", &image);
  if (samples > 1) FinishColourImage(bits, all_equal, options.channel, &image);
  else NoteGreyChannel(options.channel, &image);
  return image;
}

}  // namespace starcal::image
