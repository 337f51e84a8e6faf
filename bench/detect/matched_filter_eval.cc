// Issue 21, "matched filter": does a threshold on a matched filter at the frame's PSF FWHM find
// more faint stars (SNR 5-10) than the 3x3 box sum on the clipped 8-bit frames of
// tests/detect/clipped_frames_test.cc, without more false detections, and what would it cost?
// A measurement (docs/detection.md, "Matched filter: measured, not adopted"), not a test.
//   matched_filter_eval [frames] [min_snr]
// 1. Threshold stage alone: both statistics normalised to unit variance under the Gaussian
//    approximation (box: sum of 3 x 3 (q - level) / (3 noise); matched: sum w (q - level) /
//    (noise |w|), w the pixel-integrated Gaussian of the frame's measured FWHM, 7 x 7), on the
//    same frames: the fraction of stars whose statistic peaks above T within 1.5 px, and the
//    local maxima above T on star-free frames of the same camera (false alarms).
// 2. The whole detector: DetectStars with the box threshold at 5 (default), 4.35 (the matched
//    filter's SNR gain of ~1/0.87 at FWHM 1.8) and 4 sigma: completeness per SNR band, false.
// 3. Cost: a separable 7-tap float convolution of a 5120 x 3840 frame, against DetectStars.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <vector>

#include "starcal/detect/detect.h"
#include "starcal/image/render.h"
#include "../../tests/detect/star_field.h"

using namespace starcal;

namespace {

// Pixel-integrated Gaussian weights of FWHM `fwhm_px`, (2r + 1)^2, centred on a pixel.
std::vector<double> Kernel(double fwhm_px, int r) {
  const double s = fwhm_px / 2.3548200450309493;
  std::vector<double> g1(2 * r + 1), k((2 * r + 1) * (2 * r + 1));
  for (int i = -r; i <= r; ++i)
    g1[i + r] = 0.5 * (std::erf((i + 0.5) / (std::sqrt(2.0) * s)) - std::erf((i - 0.5) / (std::sqrt(2.0) * s)));
  for (int y = 0; y < 2 * r + 1; ++y)
    for (int x = 0; x < 2 * r + 1; ++x) k[y * (2 * r + 1) + x] = g1[x] * g1[y];
  return k;
}

// Statistic maps (unit variance for white Gaussian noise) of an image with level / noise.
std::vector<float> Statistic(const image::Image& img, double level, double noise, const std::vector<double>& k, int r) {
  const int w = img.width_px(), h = img.height_px();
  double norm = 0;
  for (double v : k) norm += v * v;
  norm = std::sqrt(norm) * noise;
  std::vector<float> out(static_cast<size_t>(w) * h, 0.0f);
  for (int y = r; y < h - r; ++y)
    for (int x = r; x < w - r; ++x) {
      double s = 0;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) s += k[(dy + r) * (2 * r + 1) + dx + r] * (img.at(x + dx, y + dy) - level);
      out[static_cast<size_t>(y) * w + x] = static_cast<float>(s / norm);
    }
  return out;
}

float PeakNear(const std::vector<float>& s, int w, double x, double y) {
  float best = -1e30f;
  for (int yy = static_cast<int>(std::floor(y - 1.5)); yy <= static_cast<int>(std::ceil(y + 1.5)); ++yy)
    for (int xx = static_cast<int>(std::floor(x - 1.5)); xx <= static_cast<int>(std::ceil(x + 1.5)); ++xx)
      if (std::hypot(xx - x, yy - y) <= 1.5) best = std::max(best, s[static_cast<size_t>(yy) * w + xx]);
  return best;
}

int MaximaAbove(const std::vector<float>& s, int w, int h, float t, int r) {
  int n = 0;
  for (int y = r + 1; y < h - r - 1; ++y)
    for (int x = r + 1; x < w - r - 1; ++x) {
      const float v = s[static_cast<size_t>(y) * w + x];
      if (v < t) continue;
      bool peak = true;
      for (int dy = -1; dy <= 1 && peak; ++dy)
        for (int dx = -1; dx <= 1 && peak; ++dx)
          if ((dx || dy) && s[static_cast<size_t>(y + dy) * w + x + dx] > v) peak = false;
      n += peak;
    }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 3;
  const double min_snr = argc > 2 ? std::atof(argv[2]) : 6.0;  // the detector's default
  const double bands[] = {5, 6, 8, 10};
  const double thresholds[] = {5.0, 4.35, 4.0};
  const double stage_t[] = {5.0, 4.5, 4.0};
  // [threshold][band] found / present, for the detector and the two threshold statistics.
  int present[3] = {0, 0, 0}, found[3][3] = {}, stage_box[3][3] = {}, stage_mf[3][3] = {};
  int detections[3] = {}, false_det[3] = {}, noise_box[3] = {}, noise_mf[3] = {};
  double fwhm_sum = 0;
  for (int f = 0; f < frames; ++f) {
    const image::RenderOptions camera = detect::testing::ClippedEightBitCamera(400 + f);
    std::vector<image::RenderStar> stars = detect::testing::GridStars(camera, 24.0, 0.0, 80 + f);
    std::vector<double> snr(stars.size());
    for (size_t i = 0; i < stars.size(); ++i) {
      snr[i] = 5.0 * std::pow(40.0, (i % 23) / 22.0);
      stars[i].flux_e = detect::testing::FluxForSnr(snr[i], stars[i].x_px, stars[i].y_px, camera);
    }
    const image::Image frame = image::RenderStarImage(stars, camera);
    image::RenderOptions empty_camera = camera;
    empty_camera.seed = 900 + f;
    const image::Image noise_frame = image::RenderStarImage({}, empty_camera);
    detect::DetectOptions options;
    options.fwhm_guess_px = 2.5;
    options.min_snr = min_snr;
    detect::DetectSummary summary;
    for (int t = 0; t < 3; ++t) {
      options.threshold_sigma = thresholds[t];
      const std::vector<detect::Detection> got = detect::DetectStars(frame, options, &summary);
      detections[t] += static_cast<int>(got.size());
      for (const auto& d : got) {
        bool near = false;
        for (const auto& s : stars) near = near || std::hypot(d.x_px - s.x_px, d.y_px - s.y_px) < 1.5;
        false_det[t] += !near;
      }
      for (size_t i = 0; i < stars.size(); ++i)
        for (int b = 0; b < 3; ++b)
          if (snr[i] >= bands[b] && snr[i] < bands[b + 1])
            found[t][b] += detect::testing::Nearest(got, stars[i].x_px, stars[i].y_px, 1.5) >= 0;
    }
    options.threshold_sigma = 5.0;
    detect::DetectStars(frame, options, &summary);
    fwhm_sum += summary.psf_fwhm_px;
    const double level = summary.background_median_adu, noise = summary.noise_median_adu;
    const std::vector<double> box(9, 1.0), mf = Kernel(summary.psf_fwhm_px, 3);
    const std::vector<float> sb = Statistic(frame, level, noise, box, 1), sm = Statistic(frame, level, noise, mf, 3);
    const std::vector<float> nb = Statistic(noise_frame, level, noise, box, 1), nm = Statistic(noise_frame, level, noise, mf, 3);
    for (int t = 0; t < 3; ++t) {
      noise_box[t] += MaximaAbove(nb, 640, 640, static_cast<float>(stage_t[t]), 3);
      noise_mf[t] += MaximaAbove(nm, 640, 640, static_cast<float>(stage_t[t]), 3);
    }
    for (size_t i = 0; i < stars.size(); ++i)
      for (int b = 0; b < 3; ++b)
        if (snr[i] >= bands[b] && snr[i] < bands[b + 1]) {
          for (int t = 0; t < 3; ++t) {
            stage_box[t][b] += PeakNear(sb, 640, stars[i].x_px, stars[i].y_px) >= stage_t[t];
            stage_mf[t][b] += PeakNear(sm, 640, stars[i].x_px, stars[i].y_px) >= stage_t[t];
          }
        }
    for (size_t i = 0; i < stars.size(); ++i)
      for (int b = 0; b < 3; ++b) present[b] += snr[i] >= bands[b] && snr[i] < bands[b + 1];
  }
  std::printf("%d clipped 8-bit frames of 640 x 640, FWHM 1.8 px (measured psf_fwhm_px %.3f); stars per SNR band "
              "5-6 / 6-8 / 8-10: %d / %d / %d\n", frames, fwhm_sum / frames, present[0], present[1], present[2]);
  std::printf("threshold stage alone (statistic peak within 1.5 px >= T; false alarms = local maxima >= T on %d "
              "star-free frames):\n", frames);
  for (int t = 0; t < 3; ++t)
    std::printf("  T = %.2f  box: %.3f / %.3f / %.3f, false alarms %d   matched: %.3f / %.3f / %.3f, false alarms %d\n",
                stage_t[t], double(stage_box[t][0]) / present[0], double(stage_box[t][1]) / present[1],
                double(stage_box[t][2]) / present[2], noise_box[t], double(stage_mf[t][0]) / present[0],
                double(stage_mf[t][1]) / present[1], double(stage_mf[t][2]) / present[2], noise_mf[t]);
  std::printf("whole detector (DetectStars, box threshold, min_snr %g):\n", min_snr);
  for (int t = 0; t < 3; ++t)
    std::printf("  threshold_sigma %.2f: completeness %.3f / %.3f / %.3f, detections %d, false %d (%.2f %%)\n",
                thresholds[t], double(found[t][0]) / present[0], double(found[t][1]) / present[1],
                double(found[t][2]) / present[2], detections[t], false_det[t], 100.0 * false_det[t] / detections[t]);
  // Cost of a separable 7-tap float convolution of a 20 Mpx frame (two passes, float rows).
  const int W = 5120, H = 3840;
  std::vector<float> in(static_cast<size_t>(W) * H, 1.0f), tmp(in.size()), out(in.size());
  const std::vector<double> k1 = [] {
    std::vector<double> g(7);
    const double s = 1.8 / 2.3548200450309493;
    for (int i = -3; i <= 3; ++i)
      g[i + 3] = 0.5 * (std::erf((i + 0.5) / (std::sqrt(2.0) * s)) - std::erf((i - 0.5) / (std::sqrt(2.0) * s)));
    return g;
  }();
  float kf[7];
  for (int i = 0; i < 7; ++i) kf[i] = static_cast<float>(k1[i]);
  double best_ms = 1e30, best_cpu_ms = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    for (int y = 0; y < H; ++y) {
      const float* r = &in[static_cast<size_t>(y) * W];
      float* o = &tmp[static_cast<size_t>(y) * W];
      for (int x = 3; x < W - 3; ++x)
        o[x] = kf[0] * r[x - 3] + kf[1] * r[x - 2] + kf[2] * r[x - 1] + kf[3] * r[x] + kf[4] * r[x + 1] +
               kf[5] * r[x + 2] + kf[6] * r[x + 3];
    }
    for (int y = 3; y < H - 3; ++y) {
      float* o = &out[static_cast<size_t>(y) * W];
      const float* rows[7];
      for (int i = 0; i < 7; ++i) rows[i] = &tmp[static_cast<size_t>(y - 3 + i) * W];
      for (int x = 0; x < W; ++x) {
        float s = 0;
        for (int i = 0; i < 7; ++i) s += kf[i] * rows[i][x];
        o[x] = s;
      }
    }
    best_cpu_ms = std::min(best_cpu_ms, 1e3 * double(std::clock() - c0) / CLOCKS_PER_SEC);
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("separable 7 x 7 float convolution of a %d x %d frame: best of 5 %.1f ms CPU, %.1f ms wall (checksum %.1f)\n",
              W, H, best_cpu_ms, best_ms, out[static_cast<size_t>(H / 2) * W + W / 2]);
  return 0;
}
