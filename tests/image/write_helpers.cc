#include "write_helpers.h"

#include <fitsio.h>
#include <png.h>
#include <tiffio.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <cstring>
#include <algorithm>
#include <stdexcept>

#include <jpeglib.h>

namespace starcal::image::testing {

std::string ScratchDir() {
  const auto dir = std::filesystem::temp_directory_path() / ("starcal_image_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

void WriteTestFits(const std::string& path, int bitpix, double bzero, double bscale, int width, int height,
                   bool empty_primary, float nan_at_origin) {
  std::remove(path.c_str());
  fitsfile* f = nullptr;
  int status = 0;
  fits_create_diskfile(&f, path.c_str(), &status);
  long naxes[2] = {width, height};
  if (empty_primary) fits_create_img(f, 8, 0, naxes, &status);
  fits_create_img(f, bitpix, 2, naxes, &status);
  if (bzero != 0.0 || bscale != 1.0) {
    fits_write_key(f, TDOUBLE, "BZERO", &bzero, nullptr, &status);
    fits_write_key(f, TDOUBLE, "BSCALE", &bscale, nullptr, &status);
    fits_set_bscale(f, bscale, bzero, &status);  // write stored values exactly
  }
  double exptime = 0.4;
  fits_write_key(f, TSTRING, "DATE-OBS", const_cast<char*>("2016-07-02T21:00:00.000"), nullptr, &status);
  fits_write_key(f, TDOUBLE, "EXPTIME", &exptime, nullptr, &status);
  std::vector<double> values(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) values[y * width + x] = bzero + bscale * Pattern(x, y, 200);
  if (nan_at_origin != 0.0f) values[0] = nan_at_origin;
  long first[2] = {1, 1};
  fits_write_pix(f, TDOUBLE, first, values.size(), values.data(), &status);
  fits_close_file(f, &status);
  if (status) throw std::runtime_error("WriteTestFits failed, status " + std::to_string(status));
}

void WriteTestTiff(const std::string& path, int bits, int samples, int width, int height, bool tiled,
                   int rows_per_strip, bool lzw) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  if (!t) throw std::runtime_error("TIFFOpen for writing failed");
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, width);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, height);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, samples);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, samples == 1 ? PHOTOMETRIC_MINISBLACK : PHOTOMETRIC_RGB);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, bits == 32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  TIFFSetField(t, TIFFTAG_COMPRESSION, lzw ? COMPRESSION_LZW : COMPRESSION_NONE);
  TIFFSetField(t, TIFFTAG_DATETIME, "2019:07:29 20:47:26");
  const unsigned max_value = bits == 8 ? 255u : 65535u;
  const int bytes = bits / 8;
  auto put = [&](uint8_t* dst, int x, int y, int s) {
    const unsigned v = Pattern(x, y, max_value) / (s + 1);
    if (bytes == 1) dst[0] = static_cast<uint8_t>(v);
    else if (bytes == 2) { uint16_t w = static_cast<uint16_t>(v); std::memcpy(dst, &w, 2); }
    else { float w = static_cast<float>(v); std::memcpy(dst, &w, 4); }
  };
  if (tiled) {
    TIFFSetField(t, TIFFTAG_TILEWIDTH, 16);
    TIFFSetField(t, TIFFTAG_TILELENGTH, 16);
    std::vector<uint8_t> tile(16 * 16 * samples * bytes);
    for (int ty = 0; ty < height; ty += 16)
      for (int tx = 0; tx < width; tx += 16) {
        std::fill(tile.begin(), tile.end(), 0);
        for (int y = 0; y < 16; ++y)
          for (int x = 0; x < 16; ++x)
            for (int s = 0; s < samples; ++s)
              if (tx + x < width && ty + y < height) put(&tile[((y * 16 + x) * samples + s) * bytes], tx + x, ty + y, s);
        TIFFWriteTile(t, tile.data(), tx, ty, 0, 0);
      }
  } else {
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, rows_per_strip);
    std::vector<uint8_t> row(width * samples * bytes);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x)
        for (int s = 0; s < samples; ++s) put(&row[(x * samples + s) * bytes], x, y, s);
      TIFFWriteScanline(t, row.data(), y, 0);
    }
  }
  TIFFClose(t);
}

void WriteTestPng(const std::string& path, int bits, bool rgb, int width, int height) {
  FILE* fp = std::fopen(path.c_str(), "wb");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) throw std::runtime_error("libpng write failed");
  png_init_io(png, fp);
  png_set_IHDR(png, info, width, height, bits, rgb ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int channels = rgb ? 3 : 1;
  const unsigned max_value = (1u << bits) - 1;
  std::vector<uint8_t> row(width * channels * 2 + 8, 0);
  for (int y = 0; y < height; ++y) {
    std::fill(row.begin(), row.end(), 0);
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) {
        const unsigned v = Pattern(x, y, max_value) / (c + 1);
        if (bits == 16) { row[(x * channels + c) * 2] = v >> 8; row[(x * channels + c) * 2 + 1] = v & 255; }
        else if (bits == 8) row[x * channels + c] = v;
        else if (v) row[x / 8] |= 0x80 >> (x % 8);  // 1-bit grey
      }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
}

void WriteTestJpeg(const std::string& path, int width, int height, const std::vector<uint8_t>& pixels,
                   int components) {
  FILE* fp = std::fopen(path.c_str(), "wb");
  jpeg_compress_struct c;
  jpeg_error_mgr err;
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  jpeg_stdio_dest(&c, fp);
  c.image_width = width;
  c.image_height = height;
  c.input_components = components;
  c.in_color_space = components == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 100, TRUE);
  for (int i = 0; i < c.num_components; ++i) c.comp_info[i].h_samp_factor = c.comp_info[i].v_samp_factor = 1;
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = const_cast<uint8_t*>(&pixels[static_cast<size_t>(c.next_scanline) * width * components]);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  std::fclose(fp);
}

static std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void TruncateCopy(const std::string& source, const std::string& target, size_t keep_bytes) {
  WriteBytes(target, Slurp(source).substr(0, keep_bytes));
}

void CorruptCopy(const std::string& source, const std::string& target, size_t offset, size_t count, uint8_t value) {
  std::string bytes = Slurp(source);
  for (size_t i = offset; i < offset + count && i < bytes.size(); ++i) bytes[i] = static_cast<char>(value);
  WriteBytes(target, bytes);
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), bytes.size());
}

size_t FileSize(const std::string& path) { return std::filesystem::file_size(path); }

}  // namespace starcal::image::testing
