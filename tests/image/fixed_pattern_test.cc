// image/fixed_pattern.h: the saturation rule of the subtraction, the per-pixel median, the
// dark frame's checks.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "starcal/core/error.h"
#include "starcal/image/fixed_pattern.h"
#include "starcal/image/image_io.h"
#include "write_helpers.h"

namespace starcal::image {
namespace {

TEST(FixedPattern, SubtractionKeepsSaturationOnTheRawPixel) {
  Image frame(4, 1, PixelFormat::kUint16);
  frame.set(0, 0, 1000);    // ordinary pixel
  frame.set(1, 0, 65535);   // saturated raw pixel, pattern +500 there
  frame.set(2, 0, 65500);   // not saturated, pattern -100: would read 65600 without the cap
  frame.set(3, 0, 20);      // below the pattern: negative result kept (float data)
  Image pattern(4, 1, PixelFormat::kFloat32);
  pattern.f32_row(0)[0] = 12.5f;
  pattern.f32_row(0)[1] = 500.0f;
  pattern.f32_row(0)[2] = -100.0f;
  pattern.f32_row(0)[3] = 30.0f;
  frame.metadata()["GAIN"] = "2";
  const Image out = SubtractFixedPattern(frame, pattern, "dark frame d.fits");
  ASSERT_EQ(out.format(), PixelFormat::kFloat32);
  EXPECT_EQ(out.at(0, 0), 987.5);
  EXPECT_EQ(out.at(1, 0), 65535.0);  // >= saturation - 0.5: still saturated for detection
  EXPECT_EQ(out.at(2, 0), 65534.0);  // capped below the saturation test
  EXPECT_EQ(out.at(3, 0), -10.0);
  EXPECT_EQ(out.saturation_adu(), 65535.0);
  EXPECT_EQ(out.MetadataText("GAIN").value(), "2");
  EXPECT_EQ(out.MetadataText("FIXED_PATTERN").value(), "dark frame d.fits");
  EXPECT_LT(out.at(2, 0), out.saturation_adu() - 0.5);
  EXPECT_GE(out.at(1, 0), out.saturation_adu() - 0.5);
  // Float frames: NaN stays NaN (masked by detection), no SATURATE invented.
  Image f(2, 1, PixelFormat::kFloat32);
  f.f32_row(0)[0] = std::numeric_limits<float>::quiet_NaN();
  f.f32_row(0)[1] = 5.0f;
  const Image g = SubtractFixedPattern(f, Image(2, 1, PixelFormat::kFloat32), "x");
  EXPECT_TRUE(std::isnan(g.at(0, 0)));
  EXPECT_EQ(g.at(1, 0), 5.0);
  EXPECT_FALSE(g.MetadataText("SATURATE").has_value());
  EXPECT_THROW(SubtractFixedPattern(frame, Image(3, 1, PixelFormat::kFloat32), "x"), OptionsError);
}

TEST(FixedPattern, MedianOfBandsOddEvenAndNonFinite) {
  const uint16_t a[] = {1, 9, 4}, b[] = {5, 2, 4}, c[] = {3, 7, 8}, d[] = {100, 0, 4};
  float out[3];
  MedianOfBands(std::vector<const uint16_t*>{a, b, c}, 3, out);
  EXPECT_EQ(out[0], 3.0f);
  EXPECT_EQ(out[1], 7.0f);
  EXPECT_EQ(out[2], 4.0f);
  MedianOfBands(std::vector<const uint16_t*>{a, b, c, d}, 3, out);
  EXPECT_EQ(out[0], 4.0f);  // (3 + 5) / 2
  EXPECT_EQ(out[1], 4.5f);  // (2 + 7) / 2
  EXPECT_EQ(out[2], 4.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float e[] = {nan, 1.0f}, f[] = {nan, 3.0f}, g[] = {nan, nan};
  MedianOfBands(std::vector<const float*>{e, f, g}, 2, out);
  EXPECT_TRUE(std::isnan(out[0]));
  EXPECT_EQ(out[1], 2.0f);
}

TEST(FixedPattern, DarkFrameIsCheckedAgainstTheCamera) {
  const std::string path = testing::ScratchDir() + "/dark.fits";
  testing::WriteTestFits(path, -32, 0, 1, 6, 5, false, std::numeric_limits<float>::quiet_NaN());
  try {
    ReadDarkFrame(path, 6, 4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.problem(), "dark frame is 6 x 5 px, the camera 6 x 4");
  }
  try {
    ReadDarkFrame(path, 6, 5);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.problem(), "dark frame has 1 non-finite pixels (NaN or Inf)");
  }
  testing::WriteTestFits(path, 16, 32768, 1, 6, 5, false);
  const Image dark = ReadDarkFrame(path, 6, 5);
  ASSERT_EQ(dark.format(), PixelFormat::kFloat32);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 6; ++x) ASSERT_EQ(dark.at(x, y), 32768.0 + testing::Pattern(x, y, 200));
}

}  // namespace
}  // namespace starcal::image
