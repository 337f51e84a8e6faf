#include "starcal/detect/detect.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "starcal/core/error.h"
#include "starcal/detect/background.h"
#include "starcal/detect/centroid.h"
#include "starcal/detect/classify.h"
#include "starcal/detect/gain_estimate.h"
#include "starcal/detect/masked_pixels.h"
#include "starcal/detect/outliers.h"
#include "starcal/detect/peaks.h"
#include "starcal/detect/segment.h"
#include "starcal/detect/internal/gaussian.h"

namespace starcal::detect {
namespace {

constexpr double kWindowedMinSigmaPx = 1.2;

// DetectStars on an image whose masked pixels (`mask`, null: none) were filled
// (FillMaskedPixels): they are left out of every centroid window.
std::vector<Detection> DetectFilled(const image::Image& image, const DetectOptions& options,
                                    const image::PixelMask* mask, DetectSummary* summary_out) {
  DetectSummary summary;
  summary.width_px = image.width_px();
  summary.height_px = image.height_px();
  const double saturation = options.saturation_adu > 0 ? options.saturation_adu : image.saturation_adu();
  const int tile_px = options.background_tile_px > 0
                          ? options.background_tile_px
                          : std::clamp(std::min(image.width_px(), image.height_px()) / 12, 32, 128);
  const BackgroundMap background(image, tile_px, options.background_clip_sigma, saturation);
  summary.background_median_adu = background.median_level_adu();
  summary.noise_median_adu = background.median_noise_adu();
  summary.saturated_fraction = background.saturated_fraction();
  summary.clipped_model_tiles = background.clipped_model_tile_fraction();
  summary.latent_level_adu = background.median_latent_level_adu();
  summary.latent_noise_adu = background.median_latent_sigma_adu();
  summary.clipped_fraction = background.median_clipped_fraction();

  const std::vector<Component> components = FindComponents(image, background, options.threshold_sigma);
  summary.components = static_cast<int>(components.size());
  std::vector<Peak> peaks;
  for (size_t k = 0; k < components.size(); ++k) {
    const Component& c = components[k];
    if (k + kPrefetchAhead < components.size()) {
      const Component& ahead = components[k + kPrefetchAhead];
      if (ahead.pixel_count <= 400) Prefetch(image, ahead.x_min - 1, ahead.x_max + 1, ahead.y_min - 1, ahead.y_max + 1);
    }
    if (c.pixel_count > options.max_component_px) { ++summary.too_large; continue; }
    if (c.pixel_count < options.min_component_px) continue;
    ComponentPeaks(image, background, c, options.threshold_sigma, &peaks);
  }

  const int radius = WindowRadiusPx(options);
  const double sigma_guess = options.fwhm_guess_px / kFwhmPerSigma;
  // Gain: the option, else the image's GAIN keyword (e/ADU, as written by the renderer and by
  // most camera software), else unknown (0).
  double gain_e_per_adu = options.gain_e_per_adu;
  summary.gain_source = GainSource::kOption;
  if (!(gain_e_per_adu > 0)) {
    const std::optional<double> keyword = image.MetadataNumber("GAIN");
    gain_e_per_adu = keyword && *keyword > 0 ? *keyword : 0.0;
    summary.gain_source = gain_e_per_adu > 0 ? GainSource::kKeyword : GainSource::kNotEstimated;
  }
  // Without a gain, the windows and fits of the stars are kept for the estimate and the refit.
  const bool estimate_gain = !(gain_e_per_adu > 0) && options.estimate_gain;
  std::vector<StarWindow> star_windows;
  std::vector<Centroid> star_fits;
  if (gain_e_per_adu > 0) {
    summary.gain_e_per_adu = gain_e_per_adu;
    summary.gain_sigma_e_per_adu = 0.0;
  }
  // Sharp pixels (hot pixels, cosmic-ray tracks): judged with the gain when there is one.
  const bool sharp_on = options.sharp_pixel_sigma > 0;
  const SharpPixelTest sharp =
      SharpPixelTest::ForPsfSigma(options.hot_pixel_min_sigma_px, options.sharp_pixel_sigma, saturation);
  const double inv_gain = gain_e_per_adu > 0 ? 1.0 / gain_e_per_adu : 0.0;
  // A single-pixel event at (x, y) above level_adu: the mean of its 4 row and column neighbours
  // below hot_pixel_neighbour_ratio of its excess (any PSF wider than a pixel has more), not
  // saturated.
  auto single_pixel_event = [&](int x, int y, double level_adu) {
    if (image.at(x, y) >= saturation - 0.5) return false;
    double sum = 0;
    int count = 0;
    const int axis[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& o : axis) {
      const int u = x + o[0], v = y + o[1];
      if (u < 0 || v < 0 || u >= image.width_px() || v >= image.height_px()) continue;
      sum += image.at(u, v) - level_adu;
      ++count;
    }
    return count > 0 && sum / count < options.hot_pixel_neighbour_ratio * (image.at(x, y) - level_adu);
  };
  // Whether the brightest pixel near peak (x, y) is a hot pixel or a track's, not a star's.
  auto event_peak = [&](int x, int y) {
    BrightestNear(image, &x, &y);
    const double level_here = background.LevelAt(x, y);
    if (image.at(x, y) >= saturation - 0.5) return false;
    return single_pixel_event(x, y, level_here) ||
           (sharp_on && sharp.IsSharp(image, x, y, level_here, background.NoiseAt(x, y), inv_gain));
  };
  std::vector<Detection> detections;
  detections.reserve(peaks.size());
  StarWindow window, completed;
  std::vector<char> other_peak;  // window pixels nearer another peak of the component
  for (size_t peak_index = 0; peak_index < peaks.size(); ++peak_index) {
    if (peak_index + kPrefetchAhead < peaks.size()) {
      const Peak& ahead = peaks[peak_index + kPrefetchAhead];
      Prefetch(image, ahead.x - radius - 1, ahead.x + radius + 1, ahead.y - radius - 1, ahead.y + radius + 1);
    }
    const Peak& peak = peaks[peak_index];
    int px = peak.x, py = peak.y;
    BrightestNear(image, &px, &py);
    double level = background.LevelAt(px, py), noise = background.NoiseAt(px, py);
    double peak_value = image.at(px, py) - level;
    int hot_x = -1, hot_y = -1;  // a hit beside the star that outshone it (masked below)
    // A single-pixel event (the series hot-pixel map's candidates), or a pixel of a track.
    const bool single_pixel = single_pixel_event(px, py, level);
    if (single_pixel || (sharp_on && sharp.IsSharp(image, px, py, level, noise, inv_gain))) {
      int star_x, star_y;
      if (options.outlier_sigma == 0 ||
          !StarBesideHotPixel(image, px, py, radius - 1, level, options.threshold_sigma * noise,
                              options.hot_pixel_neighbour_ratio, &star_x, &star_y, sharp_on ? &sharp : nullptr,
                              noise, inv_gain)) {
        ++summary.hot_pixels;
        if (single_pixel) summary.hot_pixel_candidates.push_back({px, py});
        continue;
      }
      if (single_pixel) summary.hot_pixel_candidates.push_back({px, py});
      // The star beside the hit is a peak of this component of its own: measured as that one.
      bool own_peak = false;
      for (size_t other = peak.group; peak.group >= 0 && other < peaks.size() && peaks[other].group == peak.group; ++other)
        if (other != peak_index && std::abs(peaks[other].x - star_x) <= 2 && std::abs(peaks[other].y - star_y) <= 2 &&
            !event_peak(peaks[other].x, peaks[other].y))
          own_peak = true;
      if (own_peak) {
        ++summary.hot_pixels;
        continue;
      }
      hot_x = px;
      hot_y = py;
      px = star_x;
      py = star_y;
      peak_value = image.at(px, py) - level;
    }
    uint32_t flags = peak.blended ? kFlagBlended : kFlagNone;
    int x1 = 0, y1 = 0;
    // The window of half-size r around (cx, cy): values less the background; saturated and
    // masked pixels left out (usable 0). Returns the flags it sets.
    auto fill_window = [&](int cx, int cy, int r) {
      uint32_t set = kFlagNone;
      window.x0 = std::max(0, cx - r);
      window.y0 = std::max(0, cy - r);
      x1 = std::min(image.width_px() - 1, cx + r);
      y1 = std::min(image.height_px() - 1, cy + r);
      if (window.x0 != cx - r || window.y0 != cy - r || x1 != cx + r || y1 != cy + r) set |= kFlagEdge;
      window.width = x1 - window.x0 + 1;
      window.height = y1 - window.y0 + 1;
      window.noise_adu = noise;
      window.gain_e_per_adu = gain_e_per_adu;
      window.value_adu.resize(window.width * window.height);
      window.usable.assign(window.width * window.height, 1);
      for (int y = window.y0; y <= y1; ++y)
        for (int x = window.x0; x <= x1; ++x) {
          const int k = (y - window.y0) * window.width + (x - window.x0);
          const double v = image.at(x, y);
          window.value_adu[k] = v - level;
          if (v >= saturation - 0.5) {
            window.usable[k] = 0;
            set |= kFlagSaturated;
          }
        }
      if (mask != nullptr) {
        for (int y = window.y0; y <= y1; ++y)
          for (int x = window.x0; x <= x1; ++x)
            if (mask->at(x, y)) {
              window.usable[(y - window.y0) * window.width + (x - window.x0)] = 0;
              set |= kFlagMaskedPixel;
            }
      }
      return set;
    };
    uint32_t window_flags = fill_window(px, py, radius);
    // A saturated core: its brightest pixel is any of a plateau, so the window is centred on the
    // plateau's middle and widened by its extent (the fit sees the unsaturated ring all round).
    for (int round = 0; round < 2 && (window_flags & kFlagSaturated); ++round) {
      long long sx = 0, sy = 0, n = 0;
      for (int y = window.y0; y <= y1; ++y)
        for (int x = window.x0; x <= x1; ++x)
          if (image.at(x, y) >= saturation - 0.5) { sx += x; sy += y; ++n; }
      const int cx = static_cast<int>(std::lround(double(sx) / n)), cy = static_cast<int>(std::lround(double(sy) / n));
      int extent = 0;
      for (int y = window.y0; y <= y1; ++y)
        for (int x = window.x0; x <= x1; ++x)
          if (image.at(x, y) >= saturation - 0.5) extent = std::max({extent, std::abs(x - cx), std::abs(y - cy)});
      const int r = radius + extent;
      if (cx == px && cy == py && r == x1 - px && r == y1 - py) break;
      px = cx;
      py = cy;
      level = background.LevelAt(px, py);
      noise = background.NoiseAt(px, py);
      window_flags = fill_window(px, py, r);
    }
    flags |= window_flags;
    // Deblending: pixels nearer to another peak of the same component are left out.
    other_peak.clear();
    if (peak.group >= 0) {
      other_peak.assign(window.width * window.height, 0);
      for (size_t other = peak.group; other < peaks.size() && peaks[other].group == peak.group; ++other) {
        if (other == peak_index) continue;
        if (event_peak(peaks[other].x, peaks[other].y)) continue;  // a hit: its pixels are masked below
        const int ox = peaks[other].x, oy = peaks[other].y;
        for (int y = window.y0; y <= y1; ++y)
          for (int x = window.x0; x <= x1; ++x) {
            const int own = (x - peak.x) * (x - peak.x) + (y - peak.y) * (y - peak.y);
            const int theirs = (x - ox) * (x - ox) + (y - oy) * (y - oy);
            if (theirs < own) {
              const int k = (y - window.y0) * window.width + (x - window.x0);
              window.usable[k] = 0;
              window.value_adu[k] = 0.0;
              other_peak[k] = 1;
            }
          }
      }
    }
    // Hot pixels and cosmic-ray tracks in the window: never part of the star.
    if (sharp_on && MaskSharpPixels(image, sharp, level, &window) > 0) flags |= kFlagOutlierMasked;
    const Centroid moment = FirstMomentCentroid(window, options.centroid_threshold_sigma * noise);
    if (!moment.ok) continue;
    // The hit beside the star: left out of the fit. (It stays in the starting moment: left out of
    // that as well, the second pixel of a cosmic-ray track pulled one star of the outlier test
    // 1 px off.)
    if (hot_x >= window.x0 && hot_x <= x1 && hot_y >= window.y0 && hot_y <= y1) {
      window.usable[(hot_y - window.y0) * window.width + (hot_x - window.x0)] = 0;
      flags |= kFlagOutlierMasked;
    }
    // Cosmic-ray track: several pixels on a line, no width across it (a star's is >= 0.5 px).
    if (!(flags & kFlagSaturated) && moment.pixels >= 5 && moment.axis_ratio >= 3.0 &&
        moment.minor_sigma_px < options.cosmic_max_width_px) {
      ++summary.hot_pixels;
      continue;
    }
    Centroid fit = PsfFitCentroid(window, moment.x_px, moment.y_px, sigma_guess, moment.flux_adu);
    // Hot pixels and cosmic-ray hits beside the star: masked against the fitted model, refitted.
    for (int round = 0; round < 3 && options.outlier_sigma > 0 && fit.ok; ++round) {
      if (MaskOutlierPixels(fit, options.outlier_sigma, options.outlier_relative, &window,
                            &summary.hot_pixel_candidates) == 0)
        break;
      flags |= kFlagOutlierMasked;
      const Centroid refit = PsfFitCentroid(window, fit.x_px, fit.y_px, fit.psf_sigma_px, fit.flux_adu);
      if (!refit.ok) break;
      fit = refit;
    }
    // Narrower than any PSF: the fit's width, or the second moments' when the fit failed (two
    // adjacent hot pixels often defeat a round Gaussian fit).
    const double width_px = fit.ok ? fit.psf_sigma_px : moment.psf_sigma_px;
    if (width_px < options.hot_pixel_min_sigma_px && !(flags & kFlagSaturated)) {
      ++summary.hot_pixels;
      summary.hot_pixel_candidates.push_back({px, py});
      continue;
    }
    Detection d;
    d.flags = flags;
    d.peak_adu = peak_value;
    if (moment.axis_ratio > options.max_axis_ratio) d.flags |= kFlagElongated;
    d.x_px = moment.x_px;
    d.y_px = moment.y_px;
    d.flux = moment.flux_adu;
    d.snr = moment.snr;
    d.fwhm_px = kFwhmPerSigma * moment.psf_sigma_px;
    if (fit.ok) ApplyPsfFit(fit, options.centroid, &d);
    // The moment centroids weigh every pixel: the ones left out take the fitted model's values.
    const StarWindow* moment_window = &window;
    if (options.centroid != CentroidMethod::kPsfFit && fit.ok &&
        (flags & (kFlagSaturated | kFlagMaskedPixel | kFlagOutlierMasked))) {
      completed = window;
      CompleteWithModel(fit, other_peak, &completed);
      moment_window = &completed;
      if (options.centroid == CentroidMethod::kFirstMoment) {
        const Centroid whole = FirstMomentCentroid(completed, options.centroid_threshold_sigma * noise);
        if (whole.ok) {
          d.x_px = whole.x_px;
          d.y_px = whole.y_px;
        }
      }
    }
    if (options.centroid == CentroidMethod::kWindowed) {
      // Window sigma: the PSF's (with the pixel's 1/12 px^2), but at least 1.2 px, since a narrower
      // window samples too coarsely and the centroid acquires an S-curve (0.045 px at FWHM 1.5).
      const double psf_sigma = fit.ok ? std::sqrt(fit.psf_sigma_px * fit.psf_sigma_px + 1.0 / 12.0) : sigma_guess;
      const double weight_sigma = std::max(psf_sigma, kWindowedMinSigmaPx);
      const Centroid windowed = WindowedCentroid(*moment_window, fit.ok ? fit.x_px : moment.x_px, fit.ok ? fit.y_px : moment.y_px, weight_sigma);
      if (windowed.ok) {
        d.x_px = windowed.x_px;
        d.y_px = windowed.y_px;
      }
    }
    if (!(d.snr >= options.min_snr)) {
      ++summary.low_snr;
      continue;
    }
    detections.push_back(d);
    if (estimate_gain) {
      star_windows.push_back(std::move(window));  // refilled for the next star
      star_fits.push_back(fit);
    }
  }
  if (estimate_gain) EstimateGainAndRefit(options, background, tile_px, &star_windows, &star_fits, &detections, &summary);

  // One star reached from two peaks: keep the first (brightest peak order is not guaranteed,
  // so keep the higher flux).
  std::sort(detections.begin(), detections.end(), [](const Detection& a, const Detection& b) { return a.x_px < b.x_px; });
  const double close = options.close_pair_px > 0 ? options.close_pair_px : 2.5 * options.fwhm_guess_px;
  std::vector<char> drop(detections.size(), 0);
  for (size_t i = 0; i < detections.size(); ++i) {
    for (size_t j = i + 1; j < detections.size() && detections[j].x_px - detections[i].x_px < close; ++j) {
      const double dx = detections[j].x_px - detections[i].x_px, dy = detections[j].y_px - detections[i].y_px;
      const double distance = std::hypot(dx, dy);
      if (distance < 0.5) {
        drop[detections[i].flux < detections[j].flux ? i : j] = 1;
      } else if (distance < close) {
        detections[i].flags |= kFlagBlended;
        detections[j].flags |= kFlagBlended;
      }
    }
  }
  std::vector<Detection> kept;
  kept.reserve(detections.size());
  for (size_t i = 0; i < detections.size(); ++i)
    if (!drop[i]) kept.push_back(detections[i]);
  std::sort(kept.begin(), kept.end(), [](const Detection& a, const Detection& b) { return a.flux > b.flux; });
  summary.psf_fwhm_px = FramePsfFwhm(kept);
  ClassifyStars(summary.psf_fwhm_px, &kept);
  if (options.max_stars > 0 && static_cast<int>(kept.size()) > options.max_stars) kept.resize(options.max_stars);

  summary.stars = static_cast<int>(kept.size());
  for (const Detection& d : kept) {
    summary.saturated += (d.flags & kFlagSaturated) != 0;
    summary.edge += (d.flags & kFlagEdge) != 0;
    summary.blended += (d.flags & kFlagBlended) != 0;
    summary.elongated += (d.flags & kFlagElongated) != 0;
    summary.not_star += (d.flags & kFlagNotStar) != 0;
    summary.outlier_masked += (d.flags & kFlagOutlierMasked) != 0;
    summary.masked_pixel_stars += (d.flags & kFlagMaskedPixel) != 0;
  }
  if (summary.saturated_fraction > options.max_saturated_fraction) {
    summary.usable = false;
    summary.reason = "saturated: " + std::to_string(static_cast<int>(std::lround(100 * summary.saturated_fraction))) +
                     "% of sampled pixels at the saturation level";
  } else if (summary.stars < options.min_stars_usable) {
    summary.usable = false;
    summary.reason = summary.stars == 0 ? "empty: no stars detected (cloud, cap on, or out of focus?)"
                                        : "too few stars: " + std::to_string(summary.stars) + " detected, need " +
                                              std::to_string(options.min_stars_usable);
  }
  if (summary_out != nullptr) *summary_out = std::move(summary);
  return kept;
}

}  // namespace

namespace {

// DetectStars with the frame given by reference (`owned` null: copied when pixels are masked)
// or handed over (`owned` == &image: masked pixels filled in place, no copy).
std::vector<Detection> DetectMasked(const image::Image& image, image::Image* owned, const DetectOptions& options,
                                    DetectSummary* summary_out, const image::PixelMask* bad_pixels) {
  std::string error;
  if (!options.IsValid(&error)) throw OptionsError("DetectOptions: " + error);
  if (image.empty()) throw OptionsError("DetectStars: empty image");
  const bool given = bad_pixels != nullptr && !bad_pixels->empty();
  if (given && (bad_pixels->width_px() != image.width_px() || bad_pixels->height_px() != image.height_px()))
    throw OptionsError("DetectStars: bad-pixel mask of " + std::to_string(bad_pixels->width_px()) + " x " +
                       std::to_string(bad_pixels->height_px()) + " px for an image of " +
                       std::to_string(image.width_px()) + " x " + std::to_string(image.height_px()));
  // The pixels to mask: the given ones and, in float data, the non-finite ones (FITS blanks).
  image::PixelMask non_finite = image::NonFinitePixels(image);
  const long long non_finite_count = non_finite.count();
  const image::PixelMask* mask = given ? bad_pixels : nullptr;
  if (non_finite_count > 0) {
    if (given) non_finite.Add(*bad_pixels);
    mask = &non_finite;
  }
  if (mask == nullptr) return DetectFilled(image, options, nullptr, summary_out);  // the usual case
  DetectSummary summary;
  std::vector<Detection> found;
  const double fraction = double(mask->count()) / (double(image.width_px()) * image.height_px());
  if (fraction > options.max_masked_fraction) {
    summary.width_px = image.width_px();
    summary.height_px = image.height_px();
    summary.usable = false;
    summary.reason = "masked: " + std::to_string(static_cast<int>(std::lround(100 * fraction))) +
                     "% of the pixels are masked (bad-pixel mask, hot-pixel map, NaN/Inf values)";
  } else if (owned != nullptr && !owned->is_view()) {
    FillMaskedPixelsInPlace(*mask, owned);
    found = DetectFilled(*owned, options, mask, &summary);
  } else {
    found = DetectFilled(FillMaskedPixels(image, *mask), options, mask, &summary);
  }
  summary.masked_pixels = mask->count();
  summary.non_finite_pixels = non_finite_count;
  if (summary_out != nullptr) *summary_out = std::move(summary);
  return found;
}

}  // namespace

std::vector<Detection> DetectStars(const image::Image& image, const DetectOptions& options, DetectSummary* summary_out,
                                   const image::PixelMask* bad_pixels) {
  return DetectMasked(image, nullptr, options, summary_out, bad_pixels);
}

std::vector<Detection> DetectStars(image::Image&& image, const DetectOptions& options, DetectSummary* summary_out,
                                   const image::PixelMask* bad_pixels) {
  return DetectMasked(image, &image, options, summary_out, bad_pixels);
}

}  // namespace starcal::detect
