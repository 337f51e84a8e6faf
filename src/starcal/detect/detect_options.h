#pragma once
// Options and per-frame summary of star detection.
#include <limits>
#include <string>
#include <vector>

namespace starcal::detect {

// A pixel position (column, row), SPEC section 3.
struct PixelXY {
  int x_px = 0, y_px = 0;
};

// How the reported energy centre of each star is measured.
enum class CentroidMethod {
  kFirstMoment,  // the paper's energy centre: first moment of background-subtracted pixels
                 // above centroid_threshold_sigma in the star's window
  kWindowed,     // iteratively re-centred Gaussian-weighted first moment (window sigma = PSF sigma)
  kPsfFit,       // weighted least-squares fit of a pixel-integrated 2-D Gaussian + local background
};

// "first-moment", "windowed", "psf-fit".
const char* CentroidMethodName(CentroidMethod method);
// Parses the names above; returns false for anything else.
bool ParseCentroidMethod(const std::string& name, CentroidMethod* method);

// Where the gain (e/ADU) of the PSF fit's photon-noise term came from.
enum class GainSource {
  kOption,        // DetectOptions::gain_e_per_adu
  kKeyword,       // the image's GAIN keyword
  kEstimated,     // estimated from the frame's stars' fit residuals (detect/gain_estimate.h)
  kTooFewStars,   // estimate tried, not enough star signal: background weights only
  kNotPhotonLike, // the stars' excess variance is far above the background's photon transfer
                  // (another noise or a PSF unlike the model): background weights only
  kNotEstimated,  // DetectOptions::estimate_gain false: background weights only
};

// "option", "keyword", "estimated", "none (too few stars)", "none (star residuals not photon
// noise)", "none (not estimated)".
const char* GainSourceName(GainSource source);

struct DetectOptions {
  // Background and noise maps: tile size (px; 0 = min(width, height) / 12 clamped to
  // [32, 128]) and sigma-clipping of the sampled tile pixels.
  int background_tile_px = 0;
  double background_clip_sigma = 3.0;
  // Detection threshold on the 3x3 box-summed image, in units of that sum's noise.
  double threshold_sigma = 5.0;
  // Connected components (8-connected, of the thresholded box-summed image): size limits (px).
  int min_component_px = 1;
  int max_component_px = 5000;
  // Expected PSF FWHM (px): sets the centroid window (half-size ~ 1.5 FWHM + 1) and first guess.
  double fwhm_guess_px = 2.5;
  // Centroid window half-size (px); 0 = from fwhm_guess_px.
  int window_radius_px = 0;
  CentroidMethod centroid = CentroidMethod::kPsfFit;
  // Pixels of the first-moment centroid: background-subtracted value above this many sigma.
  double centroid_threshold_sigma = 3.0;
  // Detector gain (e/ADU) for the star's photon noise in weights, SNR and sigma_px; 0 = the
  // image's GAIN keyword if present, else unknown (only the background noise map is used, and
  // sigma_px of bright stars is then optimistic).
  double gain_e_per_adu = 0.0;
  // Without a gain (option or GAIN keyword): estimate it from the stars' PSF-fit residuals
  // (detect/gain_estimate.h) and refit the stars with it; false = background weights only.
  bool estimate_gain = true;
  // Saturation level (ADU); 0 = the image's saturation_adu() (SATURATE keyword or format max).
  double saturation_adu = 0.0;
  // Hot pixel / cosmic ray: mean of the 4 neighbours below this fraction of the peak (both
  // background-subtracted), or a fitted PSF sigma below hot_pixel_min_sigma_px.
  double hot_pixel_neighbour_ratio = 0.12;
  double hot_pixel_min_sigma_px = 0.4;
  // Cosmic-ray track: >= 5 pixels above the centroid threshold, axis ratio >= 3, and a
  // second-moment width across the minor axis below this (px).
  double cosmic_max_width_px = 0.3;
  // Sharp pixels (detect/outliers.h, SharpPixelTest): pixels brighter against their row or
  // column neighbours than a PSF of sigma hot_pixel_min_sigma_px allows, by this many sigma,
  // are hot pixels or cosmic-ray tracks: never a star's peak, never a deblending peak, left out
  // of every star's window (kFlagOutlierMasked); 0 = never.
  double sharp_pixel_sigma = 5.0;
  // Outliers in a star's fit window (detect/outliers.h): pixels above the fitted model by more
  // than this many sigma and by more than outlier_relative x the model star value there are
  // masked and the star refitted (up to 3 rounds, flagged kFlagOutlierMasked); 0 = never.
  double outlier_sigma = 5.0;
  double outlier_relative = 0.5;
  // Detections with a final SNR below this are dropped.
  double min_snr = 6.0;
  // Two detections closer than this (px) are both flagged kFlagBlended; 0 = 2.5 x fwhm_guess_px.
  double close_pair_px = 0.0;
  // Second-moment axis ratio above which a star is flagged kFlagElongated.
  double max_axis_ratio = 2.0;
  // A frame with fewer stars than this is reported unusable (empty or cloudy).
  int min_stars_usable = 5;
  // A frame with more than this fraction of sampled pixels saturated is reported unusable.
  double max_saturated_fraction = 0.5;
  // Keep at most this many stars, the highest-flux ones; 0 = all.
  int max_stars = 0;
  // A frame with more than this fraction of its pixels masked (bad-pixel mask, hot-pixel map,
  // non-finite values) is reported unusable.
  double max_masked_fraction = 0.5;

  bool IsValid(std::string* error) const;
};

// Half-size (px) of a star's centroid window: window_radius_px, else max(3, ceil(1.5 x
// fwhm_guess_px) + 1).
int WindowRadiusPx(const DetectOptions& options);

// What happened on one frame. `usable` false with a one-line `reason` means the caller should
// skip the frame (empty, cloudy, all saturated), not that anything failed.
struct DetectSummary {
  int width_px = 0;
  int height_px = 0;
  double background_median_adu = 0.0;  // median of the background map
  double noise_median_adu = 0.0;       // median of the per-pixel noise map (1 sigma)
  double saturated_fraction = 0.0;     // fraction of sampled pixels at saturation
  // Noise model of the background (detect/clipped_noise.h): the fraction of background tiles
  // described by a Gaussian clipped at 0 and rounded to integers (0 = plain sigma-clipped
  // statistics everywhere), and medians over the tiles of that Gaussian's level and sigma before
  // clipping and rounding (ADU) and of the fraction of background pixels it stores as 0.
  double clipped_model_tiles = 0.0;
  double latent_level_adu = 0.0;
  double latent_noise_adu = 0.0;
  double clipped_fraction = 0.0;
  // Gain of the PSF fit's photon-noise term (e/ADU; NaN when none), its 1-sigma (e/ADU; 0 when
  // given, NaN when none), where it came from, and of an estimate (detect/gain_estimate.h): the
  // stars used, the star residuals' gain with its 1-sigma, the fitted background variance in
  // their windows over the noise map's, the PSF model error's coefficient gamma (variance
  // gamma x F x m), the background tiles' photon-transfer gain with its 1-sigma (all NaN when
  // not measured) and, when an estimate was tried and not used, why.
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double gain_e_per_adu = kNaN;
  double gain_sigma_e_per_adu = kNaN;
  GainSource gain_source = GainSource::kNotEstimated;
  int gain_stars = 0;
  double gain_stars_e_per_adu = kNaN, gain_stars_sigma_e_per_adu = kNaN;
  double gain_noise_scale = kNaN;
  double gain_psf_model_error = kNaN;
  double gain_background_e_per_adu = kNaN, gain_background_sigma_e_per_adu = kNaN;
  std::string gain_reason;
  int components = 0;                  // connected components above threshold
  int too_large = 0;                   // components over max_component_px (skipped)
  int hot_pixels = 0;                  // hot pixels and cosmic-ray hits rejected
  int low_snr = 0;                     // candidates dropped for SNR < min_snr
  int stars = 0;                       // detections returned
  int saturated = 0, edge = 0, blended = 0, elongated = 0;  // flagged among them
  int not_star = 0;                    // flagged kFlagNotStar among them (detect/classify.h)
  int outlier_masked = 0;              // flagged kFlagOutlierMasked among them
  double psf_fwhm_px = 0.0;            // the frame's point-source FWHM (NaN: too few clean stars)
  // Masked pixels (detect/detect.h): all of them (the given mask and the non-finite pixels), the
  // non-finite ones among them, and the stars flagged kFlagMaskedPixel.
  long long masked_pixels = 0;
  long long non_finite_pixels = 0;
  int masked_pixel_stars = 0;
  // Single-pixel events of this frame, candidates of a series hot-pixel map
  // (pipeline/hot_pixel_map.h): peaks rejected as hot pixels (neighbours below
  // hot_pixel_neighbour_ratio, or narrower than hot_pixel_min_sigma_px), hits masked beside a
  // star, and pixels masked as outliers of a star's fit. Cosmic-ray tracks are not included.
  std::vector<PixelXY> hot_pixel_candidates;
  bool usable = true;
  std::string reason;                  // why not usable (empty when usable)
};

}  // namespace starcal::detect
