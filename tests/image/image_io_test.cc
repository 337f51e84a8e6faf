// Readers and the FITS writer, on files written by the format libraries themselves, on the
// real tetra3 frames, and on corrupted copies.
#include <fcntl.h>
#include <fitsio.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <random>

#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/image/image_io.h"
#include "starcal/image/pixel_mask.h"
#include "write_helpers.h"

namespace starcal::image {
namespace {

using testing::Pattern;

const std::string& Dir() {
  static const std::string dir = testing::ScratchDir();
  return dir;
}

// Expects ReadImage(path) to throw InputError whose message names the file.
void ExpectInputError(const std::string& path, const std::string& expected_part = "") {
  try {
    ReadImage(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    if (!expected_part.empty()) {
      EXPECT_NE(std::string(e.what()).find(expected_part), std::string::npos) << e.what();
    }
  }
}

struct FitsCase {
  int bitpix;
  double bzero, bscale;
  PixelFormat format;
};

TEST(ReadFits, EveryBitpixWithScaling) {
  const FitsCase cases[] = {
      {8, 0, 1, PixelFormat::kUint8},         {16, 32768, 1, PixelFormat::kUint16},
      {16, 0, 1, PixelFormat::kFloat32},      {16, 100.0, 0.5, PixelFormat::kFloat32},
      {32, 0, 1, PixelFormat::kFloat32},      {32, -1000, 2, PixelFormat::kFloat32},
      {-32, 0, 1, PixelFormat::kFloat32},     {-64, 10.0, 0.25, PixelFormat::kFloat32},
  };
  for (const auto& c : cases) {
    for (bool extension : {false, true}) {
      const std::string path = Dir() + "/b" + std::to_string(c.bitpix) + "_" + std::to_string(extension) + ".fits";
      testing::WriteTestFits(path, c.bitpix, c.bzero, c.bscale, 37, 23, extension);
      const Image image = ReadImage(path);
      SCOPED_TRACE(path);
      ASSERT_EQ(image.width_px(), 37);
      ASSERT_EQ(image.height_px(), 23);
      EXPECT_EQ(image.format(), c.format);
      EXPECT_EQ(image.MetadataText("FORMAT").value(), "fits");
      EXPECT_EQ(image.MetadataNumber("BITPIX").value(), c.bitpix);
      EXPECT_EQ(image.MetadataText("DATE-OBS").value(), "2016-07-02T21:00:00.000");
      EXPECT_DOUBLE_EQ(image.MetadataNumber("EXPTIME").value(), 0.4);
      for (int y : {0, 5, 22})
        for (int x : {0, 17, 36}) EXPECT_DOUBLE_EQ(image.at(x, y), c.bzero + c.bscale * Pattern(x, y, 200));
    }
  }
}

// Writes a 16-bit unsigned FITS of Pattern(x, y, 65535) (primary HDU) followed by a second image
// HDU of 3 x 3 bytes, with CFITSIO itself.
void WriteTwoHduFits(const std::string& path, int width, int height) {
  std::filesystem::remove(path);
  fitsfile* f = nullptr;
  int status = 0;
  long naxes[2] = {width, height};
  fits_create_diskfile(&f, path.c_str(), &status);
  fits_create_img(f, USHORT_IMG, 2, naxes, &status);
  std::vector<uint16_t> pixels(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) pixels[static_cast<size_t>(y) * width + x] = static_cast<uint16_t>(Pattern(x, y, 65535));
  long first[2] = {1, 1};
  fits_write_pix(f, TUSHORT, first, static_cast<long>(pixels.size()), pixels.data(), &status);
  long small[2] = {3, 3};
  fits_create_img(f, BYTE_IMG, 2, small, &status);
  unsigned char bytes[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  fits_write_pix(f, TBYTE, first, 9, bytes, &status);
  fits_close_file(f, &status);
  ASSERT_EQ(status, 0);
}

// 16-bit unsigned pixels are read without CFITSIO's conversion (image/fits_io.cc ReadUnsigned16,
// 1 MiB blocks): every pixel as written, over several blocks and with the image in the primary HDU
// (another HDU after it) or in an extension; with remembering on (core/file_checksum.h), the
// checksum of the whole file, computed while reading, is the checksum of its bytes.
TEST(ReadFits, Unsigned16OverSeveralBlocksAndItsChecksumWhileReading) {
  const int width = 1031, height = 1021;  // 1.05 M pixels: two full 512 Ki-pixel blocks and a part
  const std::string two_hdus = Dir() + "/u16_two_hdus.fits", in_extension = Dir() + "/u16_extension.fits";
  WriteTwoHduFits(two_hdus, width, height);
  testing::WriteTestFits(in_extension, 16, 32768, 1, width, height, /*empty_primary=*/true);
  for (const std::string& path : {two_hdus, in_extension}) {
    SCOPED_TRACE(path);
    const unsigned max_value = path == two_hdus ? 65535 : 200;
    const double offset = path == two_hdus ? 0 : 32768;
    for (bool remember : {false, true}) {
      // Made old enough to be remembered (a file modified in the last 0.1 s is not).
      struct timespec times[2] = {{0, UTIME_NOW}, {0, UTIME_NOW}};
      ::clock_gettime(CLOCK_REALTIME, &times[0]);
      times[0].tv_sec -= 3600;
      times[1] = times[0];
      ASSERT_EQ(::utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
      SetRememberReadChecksums(remember);
      const Image image = ReadImage(path);
      SetRememberReadChecksums(false);
      ASSERT_EQ(image.format(), PixelFormat::kUint16);
      ASSERT_EQ(image.width_px(), width);
      ASSERT_EQ(image.height_px(), height);
      long long wrong = 0;
      for (int y = 0; y < height; ++y) {
        const uint16_t* row = image.u16_row(y);
        for (int x = 0; x < width; ++x) wrong += row[x] != offset + Pattern(x, y, max_value);
      }
      EXPECT_EQ(wrong, 0);
      std::ifstream in(path, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const std::optional<std::string> remembered = RememberedFileChecksum(path);
      EXPECT_EQ(remembered.has_value(), remember);
      if (remembered) {
        EXPECT_EQ(*remembered, BytesChecksum(bytes));
      }
    }
  }
}

TEST(ReadFits, BadFiles) {
  const std::string good = Dir() + "/good.fits";
  testing::WriteTestFits(good, 16, 32768, 1, 64, 64, false);
  const std::string truncated = Dir() + "/truncated.fits";
  testing::TruncateCopy(good, truncated, 2880 + 1000);  // header + part of the data
  ExpectInputError(truncated, "truncated");
  const std::string header_only = Dir() + "/header_only.fits";
  testing::TruncateCopy(good, header_only, 400);
  ExpectInputError(header_only);
  const std::string garbage = Dir() + "/garbage.fits";
  testing::WriteBytes(garbage, "SIMPLE  = this is not a FITS header at all");
  ExpectInputError(garbage);
}

// A NaN is FITS's blank pixel, an Inf is no value either: both are kept (detection masks them,
// image/pixel_mask.h NonFinitePixels) and counted, not an error, and the other pixels are as written.
// (Before issue 17 a NaN was replaced by the median and an Inf rejected the file.)
TEST(ReadFits, NonFinitePixelsAreKeptAndCounted) {
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    const std::string path = Dir() + "/nonfinite.fits";
    testing::WriteTestFits(path, -32, 0, 1, 8, 8, false, bad);
    const Image image = ReadImage(path);
    EXPECT_FALSE(std::isfinite(image.at(0, 0)));
    EXPECT_EQ(image.MetadataText("MASKED_PIXELS").value(), "1");
    EXPECT_EQ(image.at(3, 5), Pattern(3, 5, 200));
    const PixelMask mask = NonFinitePixels(image);
    EXPECT_EQ(mask.count(), 1);
    EXPECT_TRUE(mask.at(0, 0));
    EXPECT_FALSE(mask.at(1, 0));
  }
  // An image without one finite pixel is no image.
  const std::string all = Dir() + "/all_nan.fits";
  testing::WriteTestFits(all, -32, 0, 1, 1, 1, false, std::numeric_limits<float>::quiet_NaN());
  ExpectInputError(all, "every pixel is blank");
}

TEST(WriteFits16, RoundTripKeepsPixelsAndKeywords) {
  Image image(300, 200, PixelFormat::kUint16);
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 300; ++x) image.set(x, y, Pattern(x, y, 65535));
  image.metadata()["EXPTIME"] = "0.4";
  image.metadata()["DATE-OBS"] = "2016-07-02T21:00:00.000";
  image.metadata()["T4"] = "21.06";
  image.metadata()["not a keyword"] = "skipped";
  const std::string path = Dir() + "/written.fits";
  WriteFits16(path, image);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp-fits"));
  const Image back = ReadImage(path);
  ASSERT_EQ(back.format(), PixelFormat::kUint16);
  ASSERT_EQ(back.width_px(), 300);
  for (int y = 0; y < 200; y += 7)
    for (int x = 0; x < 300; x += 11) ASSERT_EQ(back.at(x, y), Pattern(x, y, 65535));
  EXPECT_DOUBLE_EQ(back.MetadataNumber("T4").value(), 21.06);
  EXPECT_EQ(back.MetadataText("DATE-OBS").value(), "2016-07-02T21:00:00.000");
  EXPECT_FALSE(back.MetadataText("not a keyword").has_value());
  WriteFits16(path, image);  // overwriting an existing file works
  EXPECT_THROW(WriteFits16(path, Image(4, 4, PixelFormat::kFloat32)), OptionsError);
}

TEST(ReadTiff, StripsTilesDepthsAndColour) {
  struct Case { int bits, samples; bool tiled; int rows_per_strip; bool lzw; };
  const Case cases[] = {{8, 1, false, 1, false}, {8, 1, false, 7, true}, {16, 1, false, 5, false},
                        {16, 1, true, 0, true},   {8, 1, true, 0, false}, {16, 3, false, 4, false}};
  int i = 0;
  for (const auto& c : cases) {
    const std::string path = Dir() + "/t" + std::to_string(i++) + ".tiff";
    testing::WriteTestTiff(path, c.bits, c.samples, 45, 33, c.tiled, c.rows_per_strip, c.lzw);
    SCOPED_TRACE(path);
    const Image image = ReadImage(path);
    ASSERT_EQ(image.width_px(), 45);
    ASSERT_EQ(image.height_px(), 33);
    const unsigned max_value = c.bits == 8 ? 255 : 65535;
    EXPECT_EQ(image.format(), c.samples == 3 ? PixelFormat::kFloat32 : c.bits == 8 ? PixelFormat::kUint8 : PixelFormat::kUint16);
    EXPECT_EQ(image.MetadataText("DATETIME").value(), "2019:07:29 20:47:26");
    for (int y = 0; y < 33; y += 4)
      for (int x = 0; x < 45; x += 3) {
        const double p = Pattern(x, y, max_value);
        // Colour: the channel sum, a channel at the top code stored as 3 x top code (image/colour.h).
        const double expected = c.samples == 1 ? p : p >= max_value ? 3.0 * max_value : p + std::floor(p / 2) + std::floor(p / 3);
        ASSERT_NEAR(image.at(x, y), expected, 1e-3 * std::max(1.0, expected)) << x << "," << y;
      }
  }
  const std::string big_strip = Dir() + "/t16.tiff";
  testing::WriteTestTiff(big_strip, 16, 1, 200, 100, false, 100, false);
  const std::string truncated = Dir() + "/t16_truncated.tiff";
  testing::TruncateCopy(big_strip, truncated, testing::FileSize(big_strip) / 2);
  ExpectInputError(truncated);
  const std::string header_cut = Dir() + "/t16_headercut.tiff";
  testing::TruncateCopy(big_strip, header_cut, 6);
  ExpectInputError(header_cut);
  const std::string float_tiff = Dir() + "/t32.tiff";
  testing::WriteTestTiff(float_tiff, 32, 1, 10, 10, false, 10, false);
  ExpectInputError(float_tiff, "unsupported");
}

TEST(ReadPng, DepthsColourAndBadFiles) {
  for (int bits : {8, 16}) {
    for (bool rgb : {false, true}) {
      const std::string path = Dir() + "/p" + std::to_string(bits) + (rgb ? "rgb" : "") + ".png";
      testing::WriteTestPng(path, bits, rgb, 29, 31);
      SCOPED_TRACE(path);
      const Image image = ReadImage(path);
      ASSERT_EQ(image.width_px(), 29);
      ASSERT_EQ(image.height_px(), 31);
      EXPECT_EQ(image.format(), rgb ? PixelFormat::kFloat32 : bits == 8 ? PixelFormat::kUint8 : PixelFormat::kUint16);
      const unsigned max_value = (1u << bits) - 1;
      for (int y = 0; y < 31; y += 3)
        for (int x = 0; x < 29; x += 2) {
          const double p = Pattern(x, y, max_value);
          const double expected = !rgb ? p : p >= max_value ? 3.0 * max_value : p + std::floor(p / 2) + std::floor(p / 3);
          ASSERT_NEAR(image.at(x, y), expected, 1e-3 * std::max(1.0, expected));
        }
    }
  }
  const std::string one_bit = Dir() + "/p1.png";
  testing::WriteTestPng(one_bit, 1, false, 16, 16);
  ExpectInputError(one_bit, "bit depth");
  const std::string good = Dir() + "/p16.png";
  const std::string truncated = Dir() + "/p16_truncated.png";
  testing::TruncateCopy(good, truncated, testing::FileSize(good) / 2);
  ExpectInputError(truncated);
  const std::string corrupt = Dir() + "/p16_corrupt.png";
  testing::CorruptCopy(good, corrupt, 40, 30, 0x5A);
  ExpectInputError(corrupt);
  const std::string magic_only = Dir() + "/magic_only.png";
  testing::WriteBytes(magic_only, std::string("\x89PNG\r\n\x1a\n", 8));
  ExpectInputError(magic_only);
}

TEST(ReadJpeg, GreyAndBadFiles) {
  const int w = 64, h = 48;
  std::vector<uint8_t> pixels(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) pixels[y * w + x] = static_cast<uint8_t>(40 + x + y);  // smooth ramp
  const std::string path = Dir() + "/j.jpg";
  testing::WriteTestJpeg(path, w, h, pixels);
  const Image image = ReadImage(path);
  ASSERT_EQ(image.width_px(), w);
  ASSERT_EQ(image.height_px(), h);
  EXPECT_EQ(image.format(), PixelFormat::kUint8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_NEAR(image.at(x, y), pixels[y * w + x], 2.0);  // quality 100
  const std::string truncated = Dir() + "/j_truncated.jpg";
  testing::TruncateCopy(path, truncated, testing::FileSize(path) / 2);
  ExpectInputError(truncated, "corrupt JPEG");
  const std::string header_only = Dir() + "/j_header.jpg";
  testing::TruncateCopy(path, header_only, 20);
  ExpectInputError(header_only);
}

TEST(ReadImage, ChoosesByMagicNotExtension) {
  const std::string png_named_fits = Dir() + "/actually_png.fits";
  testing::WriteTestPng(png_named_fits, 16, false, 8, 8);
  EXPECT_EQ(ReadImage(png_named_fits).MetadataText("FORMAT").value(), "png");
  const std::string text = Dir() + "/text.tiff";
  testing::WriteBytes(text, "hello, this is not an image");
  ExpectInputError(text, "magic");
  const std::string empty = Dir() + "/empty.png";
  testing::WriteBytes(empty, "");
  ExpectInputError(empty, "empty");
  ExpectInputError(Dir() + "/does_not_exist.fits", "does not exist");
  EXPECT_EQ(FormatFromMagic(std::string("II*\0", 4)), FileFormat::kTiff);
  EXPECT_EQ(FormatFromMagic("MM"), FileFormat::kUnknown);
}

const std::string kRealDir = std::string(STARCAL_SHARED_DIR) + "/data/real/tetra3";

TEST(RealFrames, Tetra3TiffAndJpeg) {
  if (!std::filesystem::exists(kRealDir)) GTEST_SKIP() << "no " << kRealDir;
  int frames = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kRealDir)) {
    if (entry.path().extension() != ".tiff") continue;
    const Image tiff = ReadImage(entry.path().string());
    EXPECT_EQ(tiff.width_px(), 1024);
    EXPECT_EQ(tiff.height_px(), 768);
    EXPECT_EQ(tiff.format(), PixelFormat::kUint16);
    // 16-bit data really uses more than 8 bits (no truncation to 8 bit).
    double max_value = 0;
    for (int y = 0; y < 768; ++y)
      for (int x = 0; x < 1024; ++x) max_value = std::max(max_value, tiff.at(x, y));
    EXPECT_GT(max_value, 255.0);
    const auto jpeg_path = entry.path().parent_path() / "jpeg" / (entry.path().stem().string() + ".jpg");
    if (std::filesystem::exists(jpeg_path)) {
      const Image jpeg = ReadImage(jpeg_path.string());
      EXPECT_EQ(jpeg.width_px(), 1024);
      EXPECT_EQ(jpeg.height_px(), 768);
      EXPECT_EQ(jpeg.format(), PixelFormat::kUint8);
    }
    ++frames;
  }
  EXPECT_EQ(frames, 8);
}

TEST(RealFrames, CorruptedCopiesAreInputErrors) {
  const std::string tiff = kRealDir + "/2019-07-29T204726_Alt40_Azi-135_Try1.tiff";
  const std::string jpeg = kRealDir + "/jpeg/2019-07-29T204726_Alt40_Azi-135_Try1.jpg";
  if (!std::filesystem::exists(tiff) || !std::filesystem::exists(jpeg)) GTEST_SKIP();
  for (double fraction : {0.001, 0.3, 0.9}) {
    const std::string cut = Dir() + "/real_cut.tiff";
    testing::TruncateCopy(tiff, cut, static_cast<size_t>(testing::FileSize(tiff) * fraction));
    ExpectInputError(cut);
    const std::string cut_jpeg = Dir() + "/real_cut.jpg";
    testing::TruncateCopy(jpeg, cut_jpeg, static_cast<size_t>(testing::FileSize(jpeg) * fraction));
    ExpectInputError(cut_jpeg);
  }
  const std::string scrambled = Dir() + "/real_scrambled.jpg";
  testing::CorruptCopy(jpeg, scrambled, 600, 4000, 0xFF);
  ExpectInputError(scrambled);
}

}  // namespace
}  // namespace starcal::image

namespace starcal::image {
namespace {

// Random corruption of every format: each mutated file is read as an image or rejected with
// InputError naming it; nothing else is thrown and nothing crashes.
TEST(ReadImage, RandomCorruptionsNeverCrash) {
  const std::string d = Dir();
  std::vector<std::string> originals = {d + "/fuzz.fits", d + "/fuzz.tiff", d + "/fuzz_tiled.tiff", d + "/fuzz.png", d + "/fuzz.jpg"};
  testing::WriteTestFits(originals[0], 16, 32768, 1, 40, 30, true);
  testing::WriteTestTiff(originals[1], 16, 1, 40, 30, false, 4, true);
  testing::WriteTestTiff(originals[2], 8, 1, 40, 30, true, 0, false);
  testing::WriteTestPng(originals[3], 16, false, 40, 30);
  std::vector<uint8_t> pixels(40 * 30);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7);
  testing::WriteTestJpeg(originals[4], 40, 30, pixels);
  std::mt19937 rng(12345);
  int read_ok = 0, rejected = 0;
  for (const std::string& original : originals) {
    const size_t size = testing::FileSize(original);
    for (int trial = 0; trial < 150; ++trial) {
      const std::string mutated = d + "/mutated" + original.substr(original.find_last_of('.'));
      if (trial % 3 == 0) {
        testing::TruncateCopy(original, mutated, std::uniform_int_distribution<size_t>(1, size - 1)(rng));
      } else {
        const size_t offset = std::uniform_int_distribution<size_t>(0, size - 1)(rng);
        const size_t count = std::uniform_int_distribution<size_t>(1, 8)(rng);
        testing::CorruptCopy(original, mutated, offset, count, static_cast<uint8_t>(rng()));
      }
      try {
        const Image image = ReadImage(mutated);
        EXPECT_GT(image.width_px(), 0);
        ++read_ok;
      } catch (const InputError& e) {
        EXPECT_EQ(e.source(), mutated);
        ++rejected;
      }
    }
  }
  std::printf("random corruptions: %d read, %d rejected with InputError\n", read_ok, rejected);
  EXPECT_GT(rejected, 100);
}

}  // namespace
}  // namespace starcal::image
