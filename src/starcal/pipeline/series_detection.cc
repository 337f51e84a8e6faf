#include "starcal/pipeline/series_detection.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <new>
#include <thread>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/image/fixed_pattern.h"
#include "starcal/image/image_io.h"
#include "starcal/series/detections_csv.h"

namespace starcal::pipeline {

bool DetectFramesOptions::IsValid(std::string* error) const {
  if (!detect.IsValid(error)) return false;
  if (!hot_pixels.IsValid(error)) return false;
  if (!fixed_pattern.IsValid(error)) return false;
  if (num_threads < 0 || num_threads > 1024) {
    if (error) *error = "threads must be in [0, 1024]";
    return false;
  }
  return true;
}

bool HasImageFrames(const series::Manifest& m) {
  for (const series::FrameSpec& f : m.frames) {
    try {
      const series::FrameStarsSource s = series::StarsSourceOf(f);
      if (s == series::FrameStarsSource::kImage || s == series::FrameStarsSource::kImageFile) return true;
    } catch (const InputError&) {  // a frame with two sources: reported by its detection / identification
    }
  }
  return false;
}

bool NeedsSeriesDetection(const series::Manifest& m, bool hot_pixel_map, const FixedPatternOptions& pattern) {
  return HasImageFrames(m) && (hot_pixel_map || pattern.mode != FixedPatternMode::kNone || m.camera.dark_frame);
}

bool WriteHotPixelsCsv(const std::string& out_dir, SeriesMasks* masks) {
  if (!masks->hot_pixel_map) return false;
  masks->hot_pixels_csv = std::filesystem::absolute(out_dir + "/hot_pixels.csv").lexically_normal().string();
  WriteFileAtomic(masks->hot_pixels_csv, detect::HotPixelsCsvText(masks->hot_pixels));
  return true;
}

std::string SeriesMasksLine(const SeriesMasks& masks) {
  return fmt::format("masked in every frame: {} pixels (bad-pixel mask {}, hot-pixel map {}: events in >= {} of {} "
                     "frames; {} frames detected again with it)",
                     masks.masked_pixels, masks.given_mask_pixels, masks.hot_pixels.size(), masks.min_frames_seen,
                     masks.frames_searched, masks.frames_redetected);
}

namespace {

// Reads one frame (the manifest's channel), subtracts the series' pattern when there is one and
// detects it with `mask` (may be null); every frame-level problem becomes a status, never a throw.
FrameStars DetectOne(const series::Manifest& m, const series::FrameSpec& f, const detect::DetectOptions& options,
                     const image::PixelMask* mask, const SeriesPattern& pattern) {
  const auto start = std::chrono::steady_clock::now();
  FrameStars pass;
  FrameDetection& r = pass.report;
  r.frame_id = f.id;
  r.image_path = f.image_path;
  r.status = "ok";
  std::string name = f.image_path.empty() ? (f.detections_path.empty() ? "frame " + f.id : f.detections_path) : f.image_path;
  try {
    const series::FrameStarsSource source = series::StarsSourceOf(f);
    if (source == series::FrameStarsSource::kImage) name = "frame " + f.id + " image";
    if (source == series::FrameStarsSource::kDetectionsFile) {
      // Given as detections: passed through after checking the CSV parses.
      r.summary.stars = static_cast<int>(series::ReadDetectionsCsv(f.detections_path).size());
      r.detections_path = f.detections_path;
    } else if (source == series::FrameStarsSource::kDetections) {
      r.summary.stars = static_cast<int>(f.detections->size());
    } else {
      image::Image read;
      if (source == series::FrameStarsSource::kImageFile)
        read = image::ReadImage(f.image_path, image::ReadOptions{m.camera.channel});
      const image::Image& img = source == series::FrameStarsSource::kImage ? *f.image : read;
      r.summary.width_px = img.width_px();
      r.summary.height_px = img.height_px();
      r.channels = img.MetadataText("CHANNELS").value_or("");
      if (img.width_px() != m.camera.width_px || img.height_px() != m.camera.height_px) {
        r.status = "unreadable";
        r.reason = fmt::format("{}: image is {} x {} px, the manifest's camera {} x {}", name, img.width_px(),
                               img.height_px(), m.camera.width_px, m.camera.height_px);
      } else {
        const bool own = source == series::FrameStarsSource::kImageFile || pattern.pattern != nullptr;
        if (pattern.pattern) read = image::SubtractFixedPattern(img, *pattern.pattern, pattern.info.description);
        pass.stars = own ? detect::DetectStars(std::move(read), options, &r.summary, mask)  // masked in place
                         : detect::DetectStars(img, options, &r.summary, mask);
        pass.detected = true;
        if (!r.summary.usable) {
          r.status = "unusable";
          r.reason = name + ": " + r.summary.reason;
          pass.stars.clear();
        }
      }
    }
  } catch (const InputError& e) {
    r.status = "unreadable";
    r.reason = e.what();
  } catch (const std::bad_alloc&) {
    r.status = "unreadable";
    r.reason = name + ": out of memory";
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
      } catch (...) {  // stop everything, rethrow below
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
bool MapMatters(const FrameStars& pass, const std::vector<detect::HotPixel>& map, const image::PixelMask* given,
                int reach_px) {
  if (pass.report.status == "unusable") return true;
  for (const detect::HotPixel& h : map) {
    if (given != nullptr && !given->empty() && given->at(h.x_px, h.y_px)) continue;
    for (const detect::Detection& d : pass.stars)
      if (std::fabs(d.x_px - h.x_px) <= reach_px && std::fabs(d.y_px - h.y_px) <= reach_px) return true;
  }
  return false;
}

}  // namespace

SeriesDetection DetectSeries(const series::Manifest& m, const DetectFramesOptions& options, const Progress& progress) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("detect: " + why);
  const int n = static_cast<int>(m.frames.size());
  const int threads = options.num_threads > 0 ? options.num_threads
                                              : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const image::PixelMask* given = m.camera.bad_pixel_mask.get();
  SeriesDetection out;
  SeriesMasks& masks = out.masks;
  masks.given_mask_path = m.camera.bad_pixel_mask_path;
  masks.given_mask_pixels = given != nullptr ? given->count() : 0;
  masks.masked_pixels = masks.given_mask_pixels;
  masks.channel = image::ColourChannelName(m.camera.channel);
  // The dark frame and / or the series median frame, subtracted from every frame.
  const SeriesPattern pattern = HasImageFrames(m) ? BuildSeriesPattern(m, options.fixed_pattern) : SeriesPattern{};
  masks.fixed_pattern = pattern.info;
  std::vector<FrameStars>& passes = out.frames;
  passes.resize(n);
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  // Pass 1: every frame with the given mask; each reports its single-pixel events.
  ForEachParallel(all, threads, [&](int i) { passes[i] = DetectOne(m, m.frames[i], options.detect, given, pattern); }, progress);
  if (!options.hot_pixel_map) return out;
  masks.hot_pixel_map = true;
  std::vector<std::vector<detect::PixelXY>> candidates;
  for (const FrameStars& p : passes)
    if (p.detected) candidates.push_back(p.report.summary.hot_pixel_candidates);
  masks.frames_searched = static_cast<int>(candidates.size());
  masks.min_frames_seen = detect::HotPixelMinFrames(masks.frames_searched, options.hot_pixels);
  masks.hot_pixels = detect::StaticHotPixels(candidates, options.hot_pixels);
  if (masks.hot_pixels.empty()) return out;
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
    passes[i] = DetectOne(m, m.frames[i], options.detect, &combined, pattern);
    passes[i].report.seconds += first_seconds;
    passes[i].report.redetected = true;
  }, nullptr);
  return out;
}

}  // namespace starcal::pipeline
