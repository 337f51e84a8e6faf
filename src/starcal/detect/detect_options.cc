#include <algorithm>
#include <cmath>

#include "starcal/detect/detect_options.h"

namespace starcal::detect {

const char* CentroidMethodName(CentroidMethod method) {
  switch (method) {
    case CentroidMethod::kFirstMoment: return "first-moment";
    case CentroidMethod::kWindowed: return "windowed";
    case CentroidMethod::kPsfFit: return "psf-fit";
  }
  return "unknown";
}

const char* GainSourceName(GainSource source) {
  switch (source) {
    case GainSource::kOption: return "option";
    case GainSource::kKeyword: return "keyword";
    case GainSource::kEstimated: return "estimated";
    case GainSource::kTooFewStars: return "none (too few stars)";
    case GainSource::kNotPhotonLike: return "none (star residuals not photon noise)";
    case GainSource::kNotEstimated: return "none (not estimated)";
  }
  return "unknown";
}

bool ParseCentroidMethod(const std::string& name, CentroidMethod* method) {
  for (CentroidMethod m : {CentroidMethod::kFirstMoment, CentroidMethod::kWindowed, CentroidMethod::kPsfFit}) {
    if (name == CentroidMethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

bool DetectOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (background_tile_px != 0 && background_tile_px < 16) return fail("background_tile_px must be 0 (auto) or >= 16");
  if (!(background_clip_sigma >= 1.5)) return fail("background_clip_sigma must be >= 1.5");
  if (!(threshold_sigma > 0)) return fail("threshold_sigma must be positive");
  if (min_component_px < 1 || max_component_px < min_component_px) return fail("need 1 <= min_component_px <= max_component_px");
  if (!(fwhm_guess_px >= 0.5 && fwhm_guess_px <= 30)) return fail("fwhm_guess_px must be in [0.5, 30]");
  if (window_radius_px < 0 || window_radius_px > 50) return fail("window_radius_px must be in [0, 50]");
  if (!(centroid_threshold_sigma >= 0)) return fail("centroid_threshold_sigma must be >= 0");
  if (!(gain_e_per_adu >= 0) || !std::isfinite(gain_e_per_adu)) return fail("gain_e_per_adu must be >= 0");
  if (!(saturation_adu >= 0)) return fail("saturation_adu must be >= 0");
  if (!(hot_pixel_neighbour_ratio >= 0 && hot_pixel_neighbour_ratio < 1)) return fail("hot_pixel_neighbour_ratio must be in [0, 1)");
  if (!(hot_pixel_min_sigma_px >= 0)) return fail("hot_pixel_min_sigma_px must be >= 0");
  if (!(cosmic_max_width_px >= 0)) return fail("cosmic_max_width_px must be >= 0");
  if (!(sharp_pixel_sigma == 0 || (sharp_pixel_sigma >= 3 && sharp_pixel_sigma <= 1000)))
    return fail("sharp_pixel_sigma must be 0 (off) or in [3, 1000]");
  if (!(outlier_sigma == 0 || outlier_sigma >= 3)) return fail("outlier_sigma must be 0 (off) or >= 3");
  if (!(outlier_relative >= 0)) return fail("outlier_relative must be >= 0");
  if (!(min_snr >= 0)) return fail("min_snr must be >= 0");
  if (!(close_pair_px >= 0)) return fail("close_pair_px must be >= 0");
  if (!(max_axis_ratio >= 1)) return fail("max_axis_ratio must be >= 1");
  if (min_stars_usable < 0) return fail("min_stars_usable must be >= 0");
  if (!(max_saturated_fraction >= 0 && max_saturated_fraction <= 1)) return fail("max_saturated_fraction must be in [0, 1]");
  if (max_stars < 0) return fail("max_stars must be >= 0");
  if (!(max_masked_fraction >= 0 && max_masked_fraction <= 1)) return fail("max_masked_fraction must be in [0, 1]");
  return true;
}

int WindowRadiusPx(const DetectOptions& options) {
  return options.window_radius_px > 0 ? options.window_radius_px
                                      : std::max(3, static_cast<int>(std::ceil(1.5 * options.fwhm_guess_px)) + 1);
}

}  // namespace starcal::detect
