#include "detect_args.h"

namespace starcal::cli {

void AddDetectionArgs(CLI::App* sub, DetectionArgs* a) {
  detect::DetectOptions& o = a->options;
  a->added = {
      sub->add_option("--threshold-sigma", o.threshold_sigma, "Detection threshold (sigma of the 3x3 box sum)")
          ->check(CLI::Range(1.0, 100.0))->capture_default_str(),
      sub->add_option("--fwhm-px", o.fwhm_guess_px, "Expected PSF FWHM (px): centroid window and first guess")
          ->check(CLI::Range(0.5, 30.0))->capture_default_str(),
      sub->add_option("--gain", o.gain_e_per_adu, "Gain (e/ADU); 0 = the image's GAIN keyword, else unknown")
          ->check(CLI::Range(0.0, 1e6))->capture_default_str(),
      sub->add_option("--min-snr", o.min_snr, "Drop detections below this SNR")->check(CLI::Range(0.0, 1e6))->capture_default_str(),
      sub->add_flag("--no-hot-pixel-map", a->no_hot_pixel_map,
                    "Do not build the series hot-pixel map (pixels that are single-pixel events in >= max(3, 50 %) of "
                    "the frames, masked in every frame); camera.bad_pixel_mask is applied either way"),
      sub->add_option("--fixed-pattern", a->fixed_pattern,
                      "none, or median: subtract the series' per-pixel median frame (less its level) from every frame "
                      "before detection (needs >= 5 image frames); camera.dark_frame is subtracted either way")
          ->check(CLI::IsMember({"none", "median"}))->capture_default_str()};
}

pipeline::FixedPatternOptions FixedPatternOptionsOf(const DetectionArgs& a) {
  pipeline::FixedPatternOptions o;
  o.mode = pipeline::FixedPatternModeFromName(a.fixed_pattern).value_or(pipeline::FixedPatternMode::kNone);
  return o;
}

std::vector<std::string> GivenDetectionArgs(const DetectionArgs& a) {
  std::vector<std::string> given;
  for (const CLI::Option* option : a.added)
    if (option->count() > 0) given.push_back(option->get_name());
  return given;
}

nlohmann::json DetectionArgsJson(const DetectionArgs& a) {
  return {{"threshold_sigma", a.options.threshold_sigma},
          {"fwhm_px", a.options.fwhm_guess_px},
          {"gain_e_per_adu", a.options.gain_e_per_adu},
          {"min_snr", a.options.min_snr},
          {"hot_pixel_map", !a.no_hot_pixel_map},
          {"fixed_pattern", a.fixed_pattern}};
}

}  // namespace starcal::cli
