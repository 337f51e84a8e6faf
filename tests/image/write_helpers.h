#pragma once
// Test helpers: write small images with the format libraries themselves (independent of the
// readers under test), and corrupt copies of files.
#include <cstdint>
#include <string>
#include <vector>

namespace starcal::image::testing {

// Deterministic test pattern value at (x, y) in [0, max_value].
inline unsigned Pattern(int x, int y, unsigned max_value) { return (x * 7919u + y * 104729u + x * y) % (max_value + 1); }

// A fresh per-process scratch folder.
std::string ScratchDir();

// FITS with the given BITPIX, BZERO/BSCALE; pixel (x, y) = bzero + bscale * stored(x, y), with
// stored = Pattern(x, y, 200) (values representable in every BITPIX). `empty_primary` puts the
// image in an extension after a data-less primary HDU.
void WriteTestFits(const std::string& path, int bitpix, double bzero, double bscale, int width, int height,
                   bool empty_primary, float nan_at_origin = 0.0f);
// TIFF of 8/16 bits, grey (1 sample) or RGB (3), strips of `rows_per_strip` or tiles of 16x16.
void WriteTestTiff(const std::string& path, int bits, int samples, int width, int height, bool tiled,
                   int rows_per_strip, bool lzw);
// PNG of 8/16 bits (or 1 for the unsupported case), grey or RGB.
void WriteTestPng(const std::string& path, int bits, bool rgb, int width, int height);
// JPEG, quality 100, from the pixel values given (row-major): grey (components 1) or RGB
// (components 3, interleaved, written without chroma subsampling).
void WriteTestJpeg(const std::string& path, int width, int height, const std::vector<uint8_t>& pixels,
                   int components = 1);

// Writes the first `keep_bytes` bytes of `source` to `target`.
void TruncateCopy(const std::string& source, const std::string& target, size_t keep_bytes);
// Copies `source` to `target` with bytes [offset, offset + count) replaced by `value`.
void CorruptCopy(const std::string& source, const std::string& target, size_t offset, size_t count, uint8_t value);
// Writes raw bytes to a file.
void WriteBytes(const std::string& path, const std::string& bytes);
// File size in bytes.
size_t FileSize(const std::string& path);

}  // namespace starcal::image::testing
