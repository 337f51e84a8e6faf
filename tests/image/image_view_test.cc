// image::Image::View: a read-only image over the caller's pixels (the Python module's numpy arrays).
#include <gtest/gtest.h>

#include <vector>

#include "starcal/core/error.h"
#include "starcal/image/image.h"

namespace starcal::image {
namespace {

TEST(ImageView, ReadsTheCallersPixelsWithoutACopy) {
  std::vector<uint16_t> pixels(6 * 4);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint16_t>(100 + i);
  const Image view = Image::View(pixels.data(), 6, 4, PixelFormat::kUint16);
  EXPECT_TRUE(view.is_view());
  EXPECT_EQ(view.width_px(), 6);
  EXPECT_EQ(view.height_px(), 4);
  EXPECT_EQ(view.u16_row(2), pixels.data() + 12);  // the same memory
  EXPECT_EQ(view.at(5, 3), 123.0);
  pixels[7] = 9;  // seen through the view
  EXPECT_EQ(view.at(1, 1), 9.0);
  EXPECT_EQ(view.saturation_adu(), 65535.0);
  EXPECT_THROW(view.f32_row(0), Error);
}

TEST(ImageView, FloatViewAndCopiesShareThePixels) {
  std::vector<float> pixels = {1.5f, 2.5f, 3.5f, 4.5f};
  const Image view = Image::View(pixels.data(), 2, 2);
  EXPECT_EQ(view.format(), PixelFormat::kFloat32);
  EXPECT_EQ(view.at(1, 1), 4.5);
  const Image copy = view;  // a copy of a view is a view of the same pixels
  EXPECT_TRUE(copy.is_view());
  EXPECT_EQ(copy.f32_row(1), pixels.data() + 2);
}

TEST(ImageView, IsReadOnlyAndChecksItsArguments) {
  std::vector<uint16_t> pixels(4, 7);
  Image view = Image::View(pixels.data(), 2, 2, PixelFormat::kUint8);
  EXPECT_EQ(view.saturation_adu(), 255.0);
  EXPECT_THROW(view.u16_row(0), Error);  // the mutable accessor
  EXPECT_THROW(view.set(0, 0, 1.0), Error);
  EXPECT_EQ(pixels[0], 7);
  EXPECT_THROW(Image::View(pixels.data(), 0, 2, PixelFormat::kUint16), OptionsError);
  EXPECT_THROW(Image::View(pixels.data(), 2, 2, PixelFormat::kFloat32), OptionsError);
  EXPECT_THROW(Image::View(static_cast<const uint16_t*>(nullptr), 2, 2, PixelFormat::kUint16), OptionsError);
  // An owning image is not a view and stays writable.
  Image owned(2, 2, PixelFormat::kUint16);
  EXPECT_FALSE(owned.is_view());
  owned.set(1, 1, 42.0);
  EXPECT_EQ(owned.at(1, 1), 42.0);
}

// Image::Uninitialised (for readers that write every pixel): the sizes checked as for the
// constructor, owning and writable storage of the format's kind.
TEST(ImageUninitialised, ChecksItsSizeAndOwnsWritablePixels) {
  EXPECT_THROW(Image::Uninitialised(0, 5, PixelFormat::kUint16), OptionsError);
  EXPECT_THROW(Image::Uninitialised(5, -1, PixelFormat::kFloat32), OptionsError);
  EXPECT_THROW(Image::Uninitialised(1 << 20, 1 << 20, PixelFormat::kUint16), OptionsError);  // over budget
  Image u16 = Image::Uninitialised(3000, 2000, PixelFormat::kUint16);  // 12 MB: a 2 MB-aligned block
  EXPECT_FALSE(u16.is_view());
  EXPECT_EQ(u16.width_px(), 3000);
  EXPECT_EQ(u16.height_px(), 2000);
  u16.u16_row(1999)[2999] = 65535;
  EXPECT_EQ(u16.at(2999, 1999), 65535.0);
  EXPECT_THROW(u16.f32_row(0), Error);
  Image f32 = Image::Uninitialised(4, 3, PixelFormat::kFloat32);
  f32.set(3, 2, -1.5);
  EXPECT_EQ(f32.at(3, 2), -1.5);
  EXPECT_THROW(f32.u16_row(0), Error);
}

}  // namespace
}  // namespace starcal::image
