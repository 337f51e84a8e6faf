#pragma once
// Reading images from files (FITS, TIFF, PNG, JPEG) and writing 16-bit FITS.
// Every reader throws InputError(path, reason) on bad input (missing, truncated or corrupt
// file, wrong magic, zero size, unsupported bit depth or layout, no finite pixel); none crashes.
// Non-finite pixels of float data (NaN, the FITS blank; +-Inf) are kept and counted in the
// metadata key MASKED_PIXELS; detection masks them.
#include <string>

#include "starcal/image/colour.h"
#include "starcal/image/image.h"

namespace starcal::image {

// File formats recognised by their first bytes.
enum class FileFormat { kUnknown, kFits, kTiff, kPng, kJpeg };

// "fits", "tiff", "png", "jpeg", "unknown".
const char* FileFormatName(FileFormat format);

// Format from the magic bytes at the start of a file (not from its extension).
FileFormat FormatFromMagic(const std::string& first_bytes);

// Reads any supported image, choosing the reader by magic bytes. Metadata gets FORMAT
// ("fits", "tiff", ...) and BITPIX (8, 16, or the FITS BITPIX) besides the file's own keys.
// options.channel picks the channel of a colour file (image/colour.h; FITS has none).
Image ReadImage(const std::string& path, const ReadOptions& options = {});

// FITS via CFITSIO: the first image HDU holding data (primary or extension), BITPIX
// 8/16/32/-32/-64 with BZERO/BSCALE applied. Unsigned 8/16-bit data (BITPIX 8, or 16 with
// BZERO 32768 and BSCALE 1) stays integer; anything else becomes float32. Pixel (i, j) of
// FITS (1-based) is (x, y) = (i - 1, j - 1). All header keywords go to the metadata.
Image ReadFits(const std::string& path);

// TIFF via libtiff, 8/16-bit unsigned, strips or tiles, any compression libtiff decodes;
// grey as is, RGB(A) as options.channel says (image/colour.h; alpha ignored). Warnings are
// silenced.
Image ReadTiff(const std::string& path, const ReadOptions& options = {});

// PNG via libpng, 8/16-bit; grey as is, colour (RGB, RGBA, palette) as options.channel says
// (image/colour.h), alpha ignored.
Image ReadPng(const std::string& path, const ReadOptions& options = {});

// JPEG via libjpeg, 8-bit; grey as is; colour: libjpeg's luminance for kSum, else the RGB
// channel asked for (a CMYK JPEG with a channel asked is refused). Any libjpeg warning
// (truncated data, corrupt segments) is an error.
Image ReadJpeg(const std::string& path, const ReadOptions& options = {});

// Writes an integer image (kUint8 or kUint16) as a 16-bit FITS primary HDU (BITPIX 16,
// BZERO 32768), atomically (temp file + rename). Metadata keys that are valid FITS keyword
// names (<= 8 chars of A-Z 0-9 - _) are written as keywords, numbers as numbers.
// Throws OptionsError for a float image, Error when the file cannot be written.
void WriteFits16(const std::string& path, const Image& image);

}  // namespace starcal::image
