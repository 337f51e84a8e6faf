// Colour frames (image/colour.h): a grey frame written as RGBA reads as the exact integer
// grey image (alpha ignored), a true colour frame as the channel sum with SATURATE.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "starcal/core/error.h"
#include "starcal/image/image_io.h"
#include "write_helpers.h"

namespace starcal::image {
namespace {

// PNG of `bits` (8 / 16), RGB or RGBA, sample c of pixel (x, y) = value(x, y, c) (c 3: alpha).
void WritePng(const std::string& path, int bits, bool alpha, int width, int height,
              const std::function<unsigned(int, int, int)>& value) {
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (fp == nullptr) throw std::runtime_error("cannot write " + path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) throw std::runtime_error("libpng write failed");
  png_init_io(png, fp);
  png_set_IHDR(png, info, width, height, bits, alpha ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int channels = alpha ? 4 : 3, bytes = bits / 8;
  std::vector<uint8_t> row(width * channels * bytes);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) {
        const unsigned v = value(x, y, c);
        uint8_t* p = &row[(x * channels + c) * bytes];
        if (bytes == 1) p[0] = static_cast<uint8_t>(v);
        else p[0] = static_cast<uint8_t>(v >> 8), p[1] = static_cast<uint8_t>(v & 255);  // big-endian
      }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
}

// 8-bit RGBA PNG: R = G = B = Pattern(x, y, 255), except channel G + `g_offset` at (1, 0);
// alpha a pattern of its own (must not matter).
void WriteRgbaPng(const std::string& path, int width, int height, int g_offset) {
  WritePng(path, 8, true, width, height, [g_offset](int x, int y, int c) -> unsigned {
    const unsigned v = testing::Pattern(x, y, 255);
    if (c == 3) return (x * 37 + y * 11) % 256;
    return c == 1 && x == 1 && y == 0 ? std::min(255u, v + g_offset) : v;
  });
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

// Channel c (0 R, 1 G, 2 B, 3 alpha) of the distinct-channel test files at (x, y).
unsigned ChannelValue(int x, int y, int c, unsigned top) {
  const unsigned p = testing::Pattern(x, y, top);
  return c == 0 ? p : c == 1 ? top - p : c == 2 ? (p * 5u + 17u) % (top + 1) : (x * 37u + y * 11u) % (top + 1);
}

// PNG of `bits` (8 / 16), RGB or RGBA, channels from ChannelValue (all different, alpha too).
void WriteChannelPng(const std::string& path, int bits, bool alpha, int width, int height) {
  const unsigned top = bits == 8 ? 255u : 65535u;
  WritePng(path, bits, alpha, width, height, [top](int x, int y, int c) { return ChannelValue(x, y, c, top); });
}

// RGB JPEG, quality 100, no chroma subsampling, of flat 8 x 8 blocks: block (bx, by) has
// R = 40 + 20 bx, G = 200 - 30 by, B = 90 (exact block colours survive the DCT to +-1).
void WriteColourJpeg(const std::string& path) {
  std::vector<uint8_t> pixels(32 * 24 * 3);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) {
      uint8_t* p = &pixels[(y * 32 + x) * 3];
      p[0] = static_cast<uint8_t>(40 + 20 * (x / 8));
      p[1] = static_cast<uint8_t>(200 - 30 * (y / 8));
      p[2] = 90;
    }
  testing::WriteTestJpeg(path, 32, 24, pixels, 3);
}

TEST(ColourChannel, PngAndTiffGiveTheChannelAskedExactlyAlphaIgnored) {
  const std::string dir = testing::ScratchDir();
  const ColourChannel channels[] = {ColourChannel::kRed, ColourChannel::kGreen, ColourChannel::kBlue};
  for (int bits : {8, 16}) {
    const unsigned top = bits == 8 ? 255u : 65535u;
    for (bool alpha : {false, true}) {
      const std::string png = dir + "/ch" + std::to_string(bits) + (alpha ? "a" : "") + ".png";
      WriteChannelPng(png, bits, alpha, 21, 13);
      // TIFF samples: R = P, G = P / 2, B = P / 3, the 4th (alpha) P / 4 (write_helpers.h).
      const std::string tiff = dir + "/ch" + std::to_string(bits) + (alpha ? "a" : "") + ".tiff";
      testing::WriteTestTiff(tiff, bits, alpha ? 4 : 3, 21, 13, alpha, 5, alpha);
      for (ColourChannel ch : channels) {
        const int c = ChannelIndex(ch);
        for (const std::string& path : {png, tiff}) {
          SCOPED_TRACE(path + " " + ColourChannelName(ch));
          const Image image = ReadImage(path, ReadOptions{ch});
          ASSERT_EQ(image.format(), bits == 8 ? PixelFormat::kUint8 : PixelFormat::kUint16);
          EXPECT_EQ(image.MetadataText("CHANNELS").value(), ColourChannelName(ch));
          EXPECT_DOUBLE_EQ(image.saturation_adu(), static_cast<double>(top));
          for (int y = 0; y < 13; ++y)
            for (int x = 0; x < 21; ++x) {
              const unsigned expected =
                  path == png ? ChannelValue(x, y, c, top) : testing::Pattern(x, y, top) / (c + 1);
              ASSERT_EQ(image.at(x, y), expected) << x << "," << y;
            }
        }
      }
      // The default, the sum: R + G + B, whatever the alpha (3 x top where a channel is at it).
      const Image sum = ReadImage(png);
      ASSERT_EQ(sum.format(), PixelFormat::kFloat32);
      EXPECT_EQ(sum.MetadataText("CHANNELS").value(), "sum R + G + B");
      for (int y = 0; y < 13; ++y)
        for (int x = 0; x < 21; ++x) {
          const unsigned r = ChannelValue(x, y, 0, top), g = ChannelValue(x, y, 1, top), b = ChannelValue(x, y, 2, top);
          const double expected = r == top || g == top || b == top ? 3.0 * top : static_cast<double>(r + g + b);
          ASSERT_EQ(sum.at(x, y), expected) << x << "," << y;
        }
    }
  }
}

TEST(ColourChannel, GreyFilesGiveTheirDataForAnyChannel) {
  const std::string dir = testing::ScratchDir();
  const std::string png = dir + "/grey_ch.png", tiff = dir + "/grey_ch.tiff", rgba = dir + "/grey_rgba_ch.png";
  testing::WriteTestPng(png, 16, false, 19, 11);
  testing::WriteTestTiff(tiff, 8, 1, 19, 11, false, 3, false);
  WriteRgbaPng(rgba, 19, 11, 0);  // grey written as RGBA: every channel the grey value
  for (const std::string& path : {png, tiff, rgba}) {
    SCOPED_TRACE(path);
    const Image plain = ReadImage(path);
    const Image green = ReadImage(path, ReadOptions{ColourChannel::kGreen});
    ASSERT_EQ(green.format(), plain.format());
    EXPECT_EQ(green.MetadataText("CHANNELS").value(),
              path == rgba ? "green" : "grey (one channel; green asked)");
    for (int y = 0; y < 11; ++y)
      for (int x = 0; x < 19; ++x) ASSERT_EQ(green.at(x, y), plain.at(x, y)) << x << "," << y;
  }
}

TEST(ColourChannel, JpegChannelsAndLuminance) {
  const std::string path = testing::ScratchDir() + "/colour.jpg";
  WriteColourJpeg(path);
  const Image red = ReadImage(path, ReadOptions{ColourChannel::kRed});
  const Image green = ReadImage(path, ReadOptions{ColourChannel::kGreen});
  const Image blue = ReadImage(path, ReadOptions{ColourChannel::kBlue});
  const Image luminance = ReadImage(path);
  ASSERT_EQ(red.format(), PixelFormat::kUint8);
  EXPECT_EQ(red.MetadataText("CHANNELS").value(), "red");
  EXPECT_EQ(luminance.MetadataText("CHANNELS").value(), "luminance Y");
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) {
      const double r = 40 + 20 * (x / 8), g = 200 - 30 * (y / 8), b = 90;
      ASSERT_NEAR(red.at(x, y), r, 1.5) << x << "," << y;
      ASSERT_NEAR(green.at(x, y), g, 1.5) << x << "," << y;
      ASSERT_NEAR(blue.at(x, y), b, 1.5) << x << "," << y;
      ASSERT_NEAR(luminance.at(x, y), 0.299 * r + 0.587 * g + 0.114 * b, 1.5) << x << "," << y;  // JFIF Y
    }
}

TEST(ColourChannel, Names) {
  for (ColourChannel c : {ColourChannel::kSum, ColourChannel::kRed, ColourChannel::kGreen, ColourChannel::kBlue})
    EXPECT_EQ(ColourChannelFromName(ColourChannelName(c)), c);
  EXPECT_FALSE(ColourChannelFromName("Red").has_value());
  EXPECT_FALSE(ColourChannelFromName("").has_value());
}

}  // namespace
}  // namespace starcal::image
