// Threshold pass and connected components against a brute-force reference (every pixel's 3x3
// box sum against the threshold of the background map, components by flood fill), for every
// vector instruction set this CPU has; and the PSF fit on noise-free stars.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include "starcal/core/error.h"
#include "starcal/detect/background.h"
#include "starcal/detect/centroid.h"
#include "starcal/detect/segment.h"
#include "starcal/image/render.h"

namespace starcal::detect {
namespace {

// Components of the pixels whose exact box sum exceeds the threshold row of the map, by flood
// fill (8-connected); border rows and columns excluded. `ambiguous` counts pixels within
// 0.01 ADU of the threshold (float rounding of the threshold may decide those either way).
std::vector<Component> BruteForce(const image::Image& image, const BackgroundMap& map, double k, int* ambiguous) {
  const int w = image.width_px(), h = image.height_px();
  std::vector<char> above(static_cast<size_t>(w) * h, 0);
  std::vector<float> threshold(w);
  *ambiguous = 0;
  for (int y = 1; y + 1 < h; ++y) {
    map.Row(y, 9.0f, static_cast<float>(3.0 * k), threshold.data());
    for (int x = 1; x + 1 < w; ++x) {
      double sum = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) sum += image.at(x + dx, y + dy);
      above[static_cast<size_t>(y) * w + x] = sum > threshold[x];
      *ambiguous += std::fabs(sum - threshold[x]) < 0.01;
    }
  }
  std::vector<Component> out;
  std::vector<int> stack;
  for (int start = 0; start < w * h; ++start) {
    if (!above[start]) continue;
    Component c;
    c.x_min = c.x_max = start % w;
    c.y_min = c.y_max = start / w;
    above[start] = 0;
    stack.assign(1, start);
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      const int x = p % w, y = p / w;
      ++c.pixel_count;
      c.x_min = std::min(c.x_min, x);
      c.x_max = std::max(c.x_max, x);
      c.y_min = std::min(c.y_min, y);
      c.y_max = std::max(c.y_max, y);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= w || v >= h || !above[static_cast<size_t>(v) * w + u]) continue;
          above[static_cast<size_t>(v) * w + u] = 0;
          stack.push_back(v * w + u);
        }
    }
    out.push_back(c);
  }
  return out;
}

// Components in a canonical order for comparison.
std::vector<Component> Sorted(std::vector<Component> c) {
  std::sort(c.begin(), c.end(), [](const Component& a, const Component& b) {
    return std::tie(a.y_min, a.x_min, a.pixel_count) < std::tie(b.y_min, b.x_min, b.pixel_count);
  });
  return c;
}

void ExpectSameComponents(const std::vector<Component>& expected, const std::vector<Component>& actual, const char* what) {
  const std::vector<Component> a = Sorted(expected), b = Sorted(actual);
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].pixel_count, b[i].pixel_count) << what << " component " << i;
    EXPECT_EQ(a[i].x_min, b[i].x_min) << what;
    EXPECT_EQ(a[i].x_max, b[i].x_max) << what;
    EXPECT_EQ(a[i].y_min, b[i].y_min) << what;
    EXPECT_EQ(a[i].y_max, b[i].y_max) << what;
  }
}

// A frame whose width is not a multiple of the 32-column blocks, with a vignetting dome, stars
// (some saturated), hot pixels, and stars touching the borders.
image::Image TestFrame(double sky_e, unsigned seed) {
  image::RenderOptions o;
  o.width_px = 1003;
  o.height_px = 517;
  o.fwhm_px = 2.0;
  o.sky_e_per_px = sky_e;
  o.read_noise_e = 8;
  o.bias_adu = 100;
  o.full_well_e = 60000;
  o.hot_pixel_fraction = 2e-4;
  o.hot_pixel_e_per_s = 3000;
  o.seed = seed;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-1, 1004), y(-1, 518), magnitude(0, 7);
  std::vector<image::RenderStar> stars;
  for (int i = 0; i < 300; ++i) stars.push_back({x(rng), y(rng), 4e5 * std::pow(10.0, -0.4 * magnitude(rng))});
  image::Image frame = image::RenderStarImage(stars, o);
  // Vignetting: the sky falls by 30% towards the corners.
  for (int v = 0; v < frame.height_px(); ++v)
    for (int u = 0; u < frame.width_px(); ++u) {
      const double r2 = std::pow((u - 501.0) / 501.0, 2) + std::pow((v - 258.0) / 258.0, 2);
      frame.set(u, v, std::min(65535.0, frame.at(u, v) + sky_e * 0.3 * (1.0 - r2 / 2.0)));
    }
  return frame;
}

TEST(FindComponents, EveryInstructionSetMatchesBruteForce) {
  for (double sky_e : {50.0, 7150.0}) {  // 7150 e: box sums and thresholds near the 16-bit limit
    const image::Image frame = TestFrame(sky_e, 7);
    const BackgroundMap map(frame, 64, 3.0, 65535);
    int ambiguous = 0;
    const std::vector<Component> expected = BruteForce(frame, map, 5.0, &ambiguous);
    ASSERT_EQ(ambiguous, 0) << "a box sum within 0.01 ADU of the threshold: pick another seed";
    EXPECT_GT(expected.size(), 100u) << sky_e;
    for (Vectorization v : {Vectorization::kScalar, Vectorization::kAvx2, Vectorization::kAvx512, Vectorization::kAuto}) {
      if (!CpuSupports(v)) {
        EXPECT_THROW(FindComponents(frame, map, 5.0, v), OptionsError);
        continue;
      }
      ExpectSameComponents(expected, FindComponents(frame, map, 5.0, v), "uint16");
    }
    // The same pixels as float take the float path.
    image::Image as_float(frame.width_px(), frame.height_px(), image::PixelFormat::kFloat32);
    for (int y = 0; y < frame.height_px(); ++y)
      for (int x = 0; x < frame.width_px(); ++x) as_float.set(x, y, frame.at(x, y));
    ExpectSameComponents(expected, FindComponents(as_float, map, 5.0), "float");
  }
}

// Pixel-integrated Gaussian, written here independently of the detector.
double PixelIntegral(int x, int y, double cx, double cy, double sigma) {
  const double s = sigma * std::sqrt(2.0);
  auto axis = [s](int i, double c) { return 0.5 * (std::erf((i + 0.5 - c) / s) - std::erf((i - 0.5 - c) / s)); };
  return axis(x, cx) * axis(y, cy);
}

TEST(PsfFitCentroid, RecoversNoiseFreeStarsInSmallAndWideWindows) {
  struct Case {
    int radius;
    double sigma;
  } cases[] = {{4, 0.85}, {4, 0.45}, {20, 0.35}, {20, 2.5}, {40, 0.3}};
  for (const Case& k : cases) {
    StarWindow w;
    const int px = 100, py = 60;
    w.x0 = px - k.radius;
    w.y0 = py - k.radius;
    w.width = w.height = 2 * k.radius + 1;
    w.noise_adu = 10.0;
    w.gain_e_per_adu = 1.0;
    const double cx = px + 0.3127, cy = py - 0.2418, flux = 5e4, background = 3.0;
    for (int y = w.y0; y < w.y0 + w.height; ++y)
      for (int x = w.x0; x < w.x0 + w.width; ++x) w.value_adu.push_back(flux * PixelIntegral(x, y, cx, cy, k.sigma) + background);
    w.usable.assign(w.value_adu.size(), 1);
    const Centroid c = PsfFitCentroid(w, px + 0.1, py, 0.85, 0.7 * flux);
    ASSERT_TRUE(c.ok) << k.radius << " " << k.sigma;
    EXPECT_NEAR(c.x_px, cx, 1e-5) << k.radius << " " << k.sigma;
    EXPECT_NEAR(c.y_px, cy, 1e-5) << k.radius << " " << k.sigma;
    EXPECT_NEAR(c.psf_sigma_px, k.sigma, 1e-5) << k.radius;
    EXPECT_NEAR(c.flux_adu, flux, 1e-3 * flux) << k.radius;
  }
}

}  // namespace
}  // namespace starcal::detect
