#include "starcal/pipeline/detect_frames.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <new>
#include <thread>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/detect/detect.h"
#include "starcal/image/image_io.h"
#include "starcal/series/detections_csv.h"

namespace starcal::pipeline {

bool DetectFramesOptions::IsValid(std::string* error) const {
  if (!detect.IsValid(error)) return false;
  if (!hot_pixels.IsValid(error)) return false;
  if (num_threads < 0 || num_threads > 1024) {
    if (error) *error = "threads must be in [0, 1024]";
    return false;
  }
  return true;
}

namespace {

// One frame's outcome with its stars (written after the last pass).
struct FramePass {
  FrameDetection report;
  std::vector<detect::Detection> found;
  bool detected = false;  // the image was read and detection ran
};

// Reads and detects one frame with `mask` (may be null); every frame-level problem becomes a
// status, never a throw.
FramePass DetectOne(const series::Manifest& m, const series::FrameSpec& f, const detect::DetectOptions& options,
                    const image::PixelMask* mask) {
  const auto start = std::chrono::steady_clock::now();
  FramePass pass;
  FrameDetection& r = pass.report;
  r.frame_id = f.id;
  r.image_path = f.image_path;
  r.status = "ok";
  try {
    if (f.image_path.empty()) {
      // Given as detections: pass the CSV through after checking it parses.
      r.summary.stars = static_cast<int>(series::ReadDetectionsCsv(f.detections_path).size());
      r.detections_path = f.detections_path;
    } else {
      image::Image img = image::ReadImage(f.image_path);
      r.summary.width_px = img.width_px();
      r.summary.height_px = img.height_px();
      if (img.width_px() != m.camera.width_px || img.height_px() != m.camera.height_px) {
        r.status = "unreadable";
        r.reason = fmt::format("{}: image is {} x {} px, the manifest's camera {} x {}", f.image_path,
                               img.width_px(), img.height_px(), m.camera.width_px, m.camera.height_px);
      } else {
        pass.found = detect::DetectStars(std::move(img), options, &r.summary, mask);  // masked in place
        pass.detected = true;
        if (!r.summary.usable) {
          r.status = "unusable";
          r.reason = f.image_path + ": " + r.summary.reason;
        }
      }
    }
  } catch (const InputError& e) {
    r.status = "unreadable";
    r.reason = e.what();
  } catch (const std::bad_alloc&) {
    r.status = "unreadable";
    r.reason = (f.image_path.empty() ? f.detections_path : f.image_path) + ": out of memory";
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return pass;
}

// Runs body(i) for every index of `indices` on `threads` threads; the first exception stops
// the others and is rethrown. progress(done, total) after each.
void ForEachParallel(const std::vector<int>& indices, int threads, const std::function<void(int)>& body,
                     const Progress& progress) {
  const int n = static_cast<int>(indices.size());
  threads = std::max(1, std::min(threads, n));
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex, error_mutex;
  std::exception_ptr first_error;
  auto worker = [&]() {
    for (int k = next++; k < n; k = next++) {
      try {
        body(indices[k]);
      } catch (...) {  // e.g. the output folder is not writable: stop everything, rethrow below
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        next = n;
      }
      const int d = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(d, n);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (first_error) std::rethrow_exception(first_error);
}

// True when the map changes what detection measures on this frame: it was unusable, or a map
// pixel (not already in the given mask) lies within `reach_px` (Chebyshev) of one of its stars.
bool MapMatters(const FramePass& pass, const std::vector<detect::HotPixel>& map, const image::PixelMask* given,
                int reach_px) {
  if (pass.report.status == "unusable") return true;
  for (const detect::HotPixel& h : map) {
    if (given != nullptr && !given->empty() && given->at(h.x_px, h.y_px)) continue;
    for (const detect::Detection& d : pass.found)
      if (std::fabs(d.x_px - h.x_px) <= reach_px && std::fabs(d.y_px - h.y_px) <= reach_px) return true;
  }
  return false;
}

}  // namespace

std::vector<FrameDetection> DetectFrames(const series::Manifest& m, const DetectFramesOptions& options,
                                         const std::string& out_dir, const Progress& progress, SeriesMasks* masks_out) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("detect: " + why);
  MakeDirectories(out_dir + "/frames");
  const std::string abs_out = std::filesystem::absolute(out_dir).lexically_normal().string();
  const int n = static_cast<int>(m.frames.size());
  const int threads = options.num_threads > 0 ? options.num_threads
                                              : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const image::PixelMask* given = m.camera.bad_pixel_mask.get();
  SeriesMasks masks;
  masks.given_mask_path = m.camera.bad_pixel_mask_path;
  masks.given_mask_pixels = given != nullptr ? given->count() : 0;
  masks.masked_pixels = masks.given_mask_pixels;
  std::vector<FramePass> passes(n);
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  // Pass 1: every frame with the given mask; each reports its single-pixel events.
  ForEachParallel(all, threads, [&](int i) { passes[i] = DetectOne(m, m.frames[i], options.detect, given); }, progress);
  if (options.hot_pixel_map) {
    masks.hot_pixel_map = true;
    std::vector<std::vector<detect::PixelXY>> candidates;
    for (const FramePass& p : passes)
      if (p.detected) candidates.push_back(p.report.summary.hot_pixel_candidates);
    masks.frames_searched = static_cast<int>(candidates.size());
    masks.min_frames_seen = detect::HotPixelMinFrames(masks.frames_searched, options.hot_pixels);
    masks.hot_pixels = detect::StaticHotPixels(candidates, options.hot_pixels);
    if (!masks.hot_pixels.empty()) {
      // Pass 2: the frames where the map matters, with the given mask and the map.
      image::PixelMask combined = detect::HotPixelMask(masks.hot_pixels, m.camera.width_px, m.camera.height_px);
      if (given != nullptr) combined.Add(*given);
      masks.masked_pixels = combined.count();
      const int reach_px = detect::WindowRadiusPx(options.detect) + 1;
      std::vector<int> again;
      for (int i = 0; i < n; ++i)
        if (passes[i].detected && MapMatters(passes[i], masks.hot_pixels, given, reach_px)) again.push_back(i);
      masks.frames_redetected = static_cast<int>(again.size());
      ForEachParallel(again, threads, [&](int i) {
        const double first_seconds = passes[i].report.seconds;
        passes[i] = DetectOne(m, m.frames[i], options.detect, &combined);
        passes[i].report.seconds += first_seconds;
        passes[i].report.redetected = true;
      }, nullptr);
    }
    // (Written only when some frame is usable: a detect run that fails leaves nothing.)
    if (std::any_of(passes.begin(), passes.end(), [](const FramePass& p) { return p.report.status == "ok"; })) {
      masks.hot_pixels_csv = abs_out + "/hot_pixels.csv";
      WriteFileAtomic(masks.hot_pixels_csv, detect::HotPixelsCsvText(masks.hot_pixels));
    }
  }
  std::vector<FrameDetection> results(n);
  for (int i = 0; i < n; ++i) {
    FramePass& p = passes[i];
    if (p.detected && p.report.status == "ok") {
      p.report.detections_path = abs_out + "/frames/" + m.frames[i].id + ".csv";
      WriteFileAtomic(p.report.detections_path, series::DetectionsCsvText(p.found));
    }
    results[i] = std::move(p.report);
  }
  if (masks_out != nullptr) *masks_out = std::move(masks);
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
  }
  return out;
}

}  // namespace starcal::pipeline
