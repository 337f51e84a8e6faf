#include "starcal/pipeline/detect_frames.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/series/detections_csv.h"

namespace starcal::pipeline {

std::vector<FrameDetection> DetectFrames(const series::Manifest& m, const DetectFramesOptions& options,
                                         const std::string& out_dir, const Progress& progress, SeriesMasks* masks_out) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("detect: " + why);
  MakeDirectories(out_dir + "/frames");
  const std::string abs_out = std::filesystem::absolute(out_dir).lexically_normal().string();
  SeriesDetection detected = DetectSeries(m, options, progress);
  std::vector<FrameStars>& passes = detected.frames;
  // (hot_pixels.csv is written only when some frame is usable: a detect run that fails leaves nothing.)
  if (std::any_of(passes.begin(), passes.end(), [](const FrameStars& p) { return p.report.status == "ok"; }))
    WriteHotPixelsCsv(out_dir, &detected.masks);
  const int n = static_cast<int>(m.frames.size());
  std::vector<FrameDetection> results(n);
  for (int i = 0; i < n; ++i) {
    FrameStars& p = passes[i];
    if (p.detected && p.report.status == "ok") {
      p.report.detections_path = abs_out + "/frames/" + m.frames[i].id + ".csv";
      WriteFileAtomic(p.report.detections_path, series::DetectionsCsvText(p.stars));
    }
    results[i] = std::move(p.report);
  }
  if (masks_out != nullptr) *masks_out = std::move(detected.masks);
  return results;
}

series::Manifest DetectedManifest(const series::Manifest& m, const std::vector<FrameDetection>& frames) {
  series::Manifest out = m;
  out.frames.clear();
  for (size_t i = 0; i < m.frames.size() && i < frames.size(); ++i) {
    if (frames[i].status != "ok") continue;
    series::FrameSpec f = m.frames[i];
    f.image_path.clear();
    f.detections_path = frames[i].detections_path;
    out.frames.push_back(f);
  }
  return out;
}

nlohmann::json DetectionSummaryJson(const std::vector<FrameDetection>& frames, const SeriesMasks* masks) {
  // A number, or null when not finite (JSON has no NaN).
  auto number_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json list = nlohmann::json::array();
  int ok = 0, unusable = 0, unreadable = 0;
  long long stars = 0;
  double seconds = 0;
  for (const auto& f : frames) {
    if (f.status == "ok") ++ok;
    if (f.status == "unusable") ++unusable;
    if (f.status == "unreadable") ++unreadable;
    stars += f.summary.stars;
    seconds += f.seconds;
    const detect::DetectSummary& s = f.summary;
    nlohmann::json j = {{"id", f.frame_id},
                        {"status", f.status},
                        {"usable", f.status == "ok"},
                        {"reason", f.reason},
                        {"image", f.image_path},
                        {"detections", f.detections_path},
                        {"stars", s.stars},
                        {"width_px", s.width_px},
                        {"height_px", s.height_px},
                        {"background_adu", s.background_median_adu},
                        {"noise_adu", s.noise_median_adu},
                        {"saturated_pixel_fraction", s.saturated_fraction},
                        {"noise_model", {{"clipped_quantised_tiles", s.clipped_model_tiles},
                                         {"latent_level_adu", s.latent_level_adu},
                                         {"latent_sigma_adu", s.latent_noise_adu},
                                         {"clipped_fraction", s.clipped_fraction}}},
                        {"gain_e_per_adu", number_or_null(s.gain_e_per_adu)},
                        {"gain_sigma_e_per_adu", number_or_null(s.gain_sigma_e_per_adu)},
                        {"gain_source", detect::GainSourceName(s.gain_source)},
                        {"gain_stars", s.gain_stars},
                        {"gain_stars_e_per_adu", number_or_null(s.gain_stars_e_per_adu)},
                        {"gain_stars_sigma_e_per_adu", number_or_null(s.gain_stars_sigma_e_per_adu)},
                        {"gain_noise_scale", number_or_null(s.gain_noise_scale)},
                        {"gain_psf_model_error", number_or_null(s.gain_psf_model_error)},
                        {"gain_background_e_per_adu", number_or_null(s.gain_background_e_per_adu)},
                        {"gain_background_sigma_e_per_adu", number_or_null(s.gain_background_sigma_e_per_adu)},
                        {"gain_reason", s.gain_reason},
                        {"background_noise_e", number_or_null(s.noise_median_adu * s.gain_e_per_adu)},
                        {"components", s.components},
                        {"too_large", s.too_large},
                        {"hot_pixels_rejected", s.hot_pixels},
                        {"low_snr_dropped", s.low_snr},
                        {"flagged", {{"saturated", s.saturated}, {"edge", s.edge}, {"blended", s.blended},
                                     {"elongated", s.elongated}, {"not_star", s.not_star},
                                     {"outlier_masked", s.outlier_masked}, {"masked_pixel", s.masked_pixel_stars}}},
                        {"masked_pixels", s.masked_pixels},
                        {"non_finite_pixels", s.non_finite_pixels},
                        {"hot_pixel_candidates", s.hot_pixel_candidates.size()},
                        {"redetected_with_hot_pixel_map", f.redetected},
                        {"psf_fwhm_px", number_or_null(s.psf_fwhm_px)},
                        {"channels", f.channels},
                        {"seconds", f.seconds}};
    list.push_back(j);
  }
  nlohmann::json out = {{"frames_total", frames.size()},
          {"frames_ok", ok},
          {"frames_unusable", unusable},
          {"frames_unreadable", unreadable},
          {"stars_total", stars},
          {"stars_per_ok_frame", ok > 0 ? double(stars) / ok : 0.0},
          {"cpu_seconds_total", seconds},
          {"frames", list}};
  if (masks != nullptr) {
    out["bad_pixels"] = {{"given_mask", masks->given_mask_path.empty() ? nlohmann::json() : nlohmann::json(masks->given_mask_path)},
                         {"given_mask_pixels", masks->given_mask_pixels},
                         {"hot_pixel_map", masks->hot_pixel_map},
                         {"hot_pixel_map_frames_searched", masks->frames_searched},
                         {"hot_pixel_map_min_frames_seen", masks->min_frames_seen},
                         {"hot_pixels", masks->hot_pixels.size()},
                         {"hot_pixels_csv", masks->hot_pixels_csv},
                         {"masked_pixels_per_frame", masks->masked_pixels},
                         {"frames_redetected", masks->frames_redetected}};
    const FixedPatternInfo& p = masks->fixed_pattern;
    out["channel"] = masks->channel;
    out["fixed_pattern"] = {{"subtracted", p.description},
                            {"dark_frame", p.dark_frame_path.empty() ? nlohmann::json() : nlohmann::json(p.dark_frame_path)},
                            {"series_median", p.median},
                            {"median_frames", p.median_frame_ids},
                            {"median_level_adu", p.median ? nlohmann::json(p.median_level_adu) : nlohmann::json()},
                            {"median_pattern_rms_adu", p.median ? nlohmann::json(p.pattern_rms_adu) : nlohmann::json()},
                            {"median_bands", p.median_bands},
                            {"median_stack_bytes", p.median_stack_bytes}};
  }
  return out;
}

}  // namespace starcal::pipeline
