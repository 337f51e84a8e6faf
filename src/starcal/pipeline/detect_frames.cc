#include "starcal/pipeline/detect_frames.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <exception>
#include <filesystem>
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
  if (num_threads < 0 || num_threads > 1024) {
    if (error) *error = "threads must be in [0, 1024]";
    return false;
  }
  return true;
}

namespace {

// Reads and detects one frame; every frame-level problem becomes a status, never a throw.
FrameDetection DetectOne(const series::Manifest& m, const series::FrameSpec& f, const detect::DetectOptions& options,
                         const std::string& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  FrameDetection r;
  r.frame_id = f.id;
  r.image_path = f.image_path;
  r.status = "ok";
  try {
    if (f.image_path.empty()) {
      // Given as detections: pass the CSV through after checking it parses.
      r.summary.stars = static_cast<int>(series::ReadDetectionsCsv(f.detections_path).size());
      r.detections_path = f.detections_path;
    } else {
      const image::Image img = image::ReadImage(f.image_path);
      r.summary.width_px = img.width_px();
      r.summary.height_px = img.height_px();
      if (img.width_px() != m.camera.width_px || img.height_px() != m.camera.height_px) {
        r.status = "unreadable";
        r.reason = fmt::format("{}: image is {} x {} px, the manifest's camera {} x {}", f.image_path,
                               img.width_px(), img.height_px(), m.camera.width_px, m.camera.height_px);
      } else {
        const std::vector<detect::Detection> found = detect::DetectStars(img, options, &r.summary);
        if (!r.summary.usable) {
          r.status = "unusable";
          r.reason = f.image_path + ": " + r.summary.reason;
        } else {
          r.detections_path = out_dir + "/frames/" + f.id + ".csv";
          WriteFileAtomic(r.detections_path, series::DetectionsCsvText(found));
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
  return r;
}

}  // namespace

std::vector<FrameDetection> DetectFrames(const series::Manifest& m, const DetectFramesOptions& options,
                                         const std::string& out_dir, const Progress& progress) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("detect: " + why);
  MakeDirectories(out_dir + "/frames");
  const std::string abs_out = std::filesystem::absolute(out_dir).lexically_normal().string();
  const int n = static_cast<int>(m.frames.size());
  int threads = options.num_threads > 0 ? options.num_threads
                                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, n));
  std::vector<FrameDetection> results(n);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex, error_mutex;
  std::exception_ptr first_error;
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        results[i] = DetectOne(m, m.frames[i], options.detect, abs_out);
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

nlohmann::json DetectionSummaryJson(const std::vector<FrameDetection>& frames) {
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
                                     {"outlier_masked", s.outlier_masked}}},
                        {"psf_fwhm_px", number_or_null(s.psf_fwhm_px)},
                        {"seconds", f.seconds}};
    list.push_back(j);
  }
  return {{"frames_total", frames.size()},
          {"frames_ok", ok},
          {"frames_unusable", unusable},
          {"frames_unreadable", unreadable},
          {"stars_total", stars},
          {"stars_per_ok_frame", ok > 0 ? double(stars) / ok : 0.0},
          {"cpu_seconds_total", seconds},
          {"frames", list}};
}

}  // namespace starcal::pipeline
