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

}  // namespace
}  // namespace starcal::image
