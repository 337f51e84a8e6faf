// Colour frames (image/colour.h): a grey frame written as RGBA reads as the exact integer
// grey image (alpha ignored), a true colour frame as the channel sum with SATURATE.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "starcal/image/image_io.h"
#include "write_helpers.h"

namespace starcal::image {
namespace {

// 8-bit RGBA PNG: R = G = B = Pattern(x, y, 255), except channel G + `g_offset` at (1, 0);
// alpha a pattern of its own (must not matter).
void WriteRgbaPng(const std::string& path, int width, int height, int g_offset) {
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (fp == nullptr) throw std::runtime_error("cannot write " + path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) throw std::runtime_error("libpng write failed");
  png_init_io(png, fp);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<uint8_t> row(width * 4);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const unsigned v = testing::Pattern(x, y, 255);
      row[4 * x] = row[4 * x + 1] = row[4 * x + 2] = static_cast<uint8_t>(v);
      if (x == 1 && y == 0) row[4 * x + 1] = static_cast<uint8_t>(std::min(255u, v + g_offset));
      row[4 * x + 3] = static_cast<uint8_t>((x * 37 + y * 11) % 256);
    }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
}

TEST(ColourFrames, GreyWrittenAsRgbaReadsAsExactEightBitGrey) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/grey_rgba.png";
  WriteRgbaPng(path, 23, 17, 0);
  const Image image = ReadImage(path);
  ASSERT_EQ(image.format(), PixelFormat::kUint8);
  EXPECT_EQ(image.MetadataText("CHANNELS").value(), "grey (R = G = B)");
  EXPECT_DOUBLE_EQ(image.saturation_adu(), 255.0);
  for (int y = 0; y < 17; ++y)
    for (int x = 0; x < 23; ++x) ASSERT_EQ(image.at(x, y), testing::Pattern(x, y, 255)) << x << "," << y;
}

TEST(ColourFrames, TrueColourIsTheChannelSumWithSaturation) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/colour_rgba.png";
  WriteRgbaPng(path, 23, 17, 1);
  const Image image = ReadImage(path);
  ASSERT_EQ(image.format(), PixelFormat::kFloat32);
  EXPECT_EQ(image.MetadataText("CHANNELS").value(), "sum R + G + B");
  EXPECT_DOUBLE_EQ(image.saturation_adu(), 765.0);
  for (int y = 0; y < 17; ++y)
    for (int x = 0; x < 23; ++x) {
      const unsigned v = testing::Pattern(x, y, 255);
      const unsigned g = x == 1 && y == 0 ? std::min(255u, v + 1) : v;
      const double expected = v == 255 || g == 255 ? 765.0 : 2.0 * v + g;
      ASSERT_EQ(image.at(x, y), expected) << x << "," << y;
    }
}

}  // namespace
}  // namespace starcal::image
