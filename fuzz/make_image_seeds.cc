// Writes the image seed corpora (<folder>/fuzz_{fits,tiff,png,jpeg}/; `make fuzz` uses
// build-sanitize/fuzz/generated-seeds, they are not committed) with the format
// libraries themselves, through the writers of the image tests (tests/image/write_helpers.h).
// Usage: fuzz_make_image_seeds <corpus folder>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "write_helpers.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus folder>\n", argv[0]);
    return 2;
  }
  namespace t = starcal::image::testing;
  const std::string root = argv[1];
  for (const char* target : {"fuzz_fits", "fuzz_tiff", "fuzz_png", "fuzz_jpeg"})
    std::filesystem::create_directories(root + "/" + target);
  const int w = 24, h = 16;
  t::WriteTestFits(root + "/fuzz_fits/u16.fits", 16, 32768.0, 1.0, w, h, false);
  t::WriteTestFits(root + "/fuzz_fits/f32_ext.fits", -32, 0.0, 1.0, w, h, true);
  t::WriteTestFits(root + "/fuzz_fits/u8.fits", 8, 0.0, 1.0, w, h, false);
  t::WriteTestTiff(root + "/fuzz_tiff/g8.tif", 8, 1, w, h, false, 4, false);
  t::WriteTestTiff(root + "/fuzz_tiff/g16_lzw.tif", 16, 1, w, h, false, 8, true);
  t::WriteTestTiff(root + "/fuzz_tiff/rgb_tiled.tif", 8, 3, 32, 32, true, 0, false);
  t::WriteTestPng(root + "/fuzz_png/g8.png", 8, false, w, h);
  t::WriteTestPng(root + "/fuzz_png/g16.png", 16, false, w, h);
  t::WriteTestPng(root + "/fuzz_png/rgb8.png", 8, true, w, h);
  std::vector<uint8_t> pixels(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) pixels[y * w + x] = static_cast<uint8_t>(t::Pattern(x, y, 255));
  t::WriteTestJpeg(root + "/fuzz_jpeg/g.jpg", w, h, pixels);
  return 0;
}
