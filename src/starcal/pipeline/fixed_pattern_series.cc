#include "starcal/pipeline/fixed_pattern_series.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/image/fixed_pattern.h"
#include "starcal/image/image_io.h"

namespace starcal::pipeline {

const char* FixedPatternModeName(FixedPatternMode mode) { return mode == FixedPatternMode::kMedian ? "median" : "none"; }

std::optional<FixedPatternMode> FixedPatternModeFromName(const std::string& name) {
  if (name == "none") return FixedPatternMode::kNone;
  if (name == "median") return FixedPatternMode::kMedian;
  return std::nullopt;
}

bool FixedPatternOptions::IsValid(std::string* error) const {
  if (max_median_frames < kMinMedianFrames || max_median_frames > 1000) {
    if (error) *error = fmt::format("max_median_frames must be in [{}, 1000]", kMinMedianFrames);
    return false;
  }
  if (median_memory_bytes < (1LL << 20)) {
    if (error) *error = "median_memory_bytes must be at least 1 MiB";
    return false;
  }
  return true;
}

namespace {

// The frame's image (read with the manifest's channel, or the in-memory one), minus the dark
// frame when given; nullopt when it cannot be read or is not of the camera's size.
std::optional<image::Image> MedianInput(const series::Manifest& m, const series::FrameSpec& f) {
  try {
    image::Image read;
    if (series::StarsSourceOf(f) == series::FrameStarsSource::kImageFile)
      read = image::ReadImage(f.image_path, image::ReadOptions{m.camera.channel});
    const image::Image& img = f.image ? *f.image : read;
    if (img.width_px() != m.camera.width_px || img.height_px() != m.camera.height_px) return std::nullopt;
    if (m.camera.dark_frame) return image::SubtractFixedPattern(img, *m.camera.dark_frame, "dark frame");
    if (f.image) return img;  // a copy: the stack below reads it band by band
    return read;
  } catch (const InputError&) {
    return std::nullopt;
  }
}

// Copies rows [y0, y0 + rows) of `img` into `band` (width x rows values of T).
template <typename T>
void CopyRows(const image::Image& img, int y0, int rows, T* band) {
  const int w = img.width_px();
  for (int r = 0; r < rows; ++r) {
    T* out = band + static_cast<size_t>(r) * w;
    if constexpr (std::is_same_v<T, uint16_t>) {
      std::memcpy(out, img.u16_row(y0 + r), sizeof(uint16_t) * w);
    } else if (img.is_integer()) {
      const uint16_t* in = img.u16_row(y0 + r);
      for (int x = 0; x < w; ++x) out[x] = in[x];
    } else {
      std::memcpy(out, img.f32_row(y0 + r), sizeof(float) * w);
    }
  }
}

// The per-pixel median of the frames `picked` into *median (float32), in bands of rows held
// as T. Returns false when a frame turned out to be float while T is uint16 (start again with
// float). *used gets the frames that could be read (decided in the first band).
template <typename T>
bool MedianFrame(const series::Manifest& m, const std::vector<int>& picked, long long budget_bytes,
                 image::Image* median, std::vector<int>* used, FixedPatternInfo* info) {
  const int w = m.camera.width_px, h = m.camera.height_px;
  used->clear();
  const long long row_bytes = static_cast<long long>(w) * sizeof(T) * static_cast<long long>(picked.size());
  const int band_rows = static_cast<int>(std::clamp<long long>(budget_bytes / row_bytes, 1, h));
  std::vector<std::vector<T>> stack(picked.size());
  info->median_bands = 0;
  for (int y0 = 0; y0 < h; y0 += band_rows) {
    const int rows = std::min(band_rows, h - y0);
    const bool first = y0 == 0;
    std::vector<const T*> bands;
    const std::vector<int> frames = first ? picked : *used;
    for (size_t k = 0; k < frames.size(); ++k) {
      std::optional<image::Image> img = MedianInput(m, m.frames[frames[k]]);
      if (!img) {
        if (first) continue;
        throw InputError(m.frames[frames[k]].image_path, "could not be read again for the series median frame");
      }
      if (std::is_same_v<T, uint16_t> && !img->is_integer()) return false;
      if (first) used->push_back(frames[k]);
      std::vector<T>& buffer = stack[bands.size()];
      buffer.resize(static_cast<size_t>(w) * rows);
      CopyRows(*img, y0, rows, buffer.data());
      bands.push_back(buffer.data());
    }
    if (first && static_cast<int>(used->size()) < kMinMedianFrames)
      throw InputError(m.path, fmt::format("the series median frame (--fixed-pattern median) needs at least {} "
                                           "image frames of the camera's size that can be read, the series has {}",
                                           kMinMedianFrames, used->size()));
    image::MedianOfBands(bands, static_cast<size_t>(w) * rows, median->f32_row(y0));
    ++info->median_bands;
  }
  info->median_stack_bytes = static_cast<long long>(w) * std::min(band_rows, h) * sizeof(T) * used->size();
  return true;
}

}  // namespace

SeriesPattern BuildSeriesPattern(const series::Manifest& m, const FixedPatternOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("fixed pattern: " + why);
  SeriesPattern out;
  FixedPatternInfo& info = out.info;
  info.dark_frame_path = m.camera.dark_frame_path;
  const std::string dark_text =
      m.camera.dark_frame ? "dark frame " + std::filesystem::path(m.camera.dark_frame_path).filename().string() : "";
  if (options.mode == FixedPatternMode::kNone) {
    if (m.camera.dark_frame) out.pattern = m.camera.dark_frame;
    info.description = dark_text;
    return out;
  }
  std::vector<int> images;
  for (int i = 0; i < static_cast<int>(m.frames.size()); ++i) {
    const series::FrameStarsSource s = series::StarsSourceOf(m.frames[i]);
    if (s == series::FrameStarsSource::kImage || s == series::FrameStarsSource::kImageFile) images.push_back(i);
  }
  if (static_cast<int>(images.size()) < kMinMedianFrames)
    throw InputError(m.path, fmt::format("the series median frame (--fixed-pattern median) needs at least {} image "
                                         "frames, the series has {}", kMinMedianFrames, images.size()));
  // Evenly spaced over the series when there are more than max_median_frames.
  const int k = std::min<int>(options.max_median_frames, static_cast<int>(images.size()));
  std::vector<int> picked;
  for (int j = 0; j < k; ++j) picked.push_back(images[static_cast<size_t>(j) * images.size() / k]);
  auto median = std::make_shared<image::Image>(m.camera.width_px, m.camera.height_px, image::PixelFormat::kFloat32);
  std::vector<int> used;
  const bool as_float = m.camera.dark_frame != nullptr;  // frames minus a dark are float
  if (as_float || !MedianFrame<uint16_t>(m, picked, options.median_memory_bytes, median.get(), &used, &info))
    MedianFrame<float>(m, picked, options.median_memory_bytes, median.get(), &used, &info);
  info.median = true;
  for (int i : used) info.median_frame_ids.push_back(m.frames[i].id);
  info.median_level_adu = image::SpatialMedian(*median);
  // pattern = median - level (+ the dark frame); a pixel without any finite value: 0.
  double sum2 = 0.0;
  long long n = 0;
  for (int y = 0; y < median->height_px(); ++y) {
    float* row = median->f32_row(y);
    const float* dark = m.camera.dark_frame ? m.camera.dark_frame->f32_row(y) : nullptr;
    for (int x = 0; x < median->width_px(); ++x) {
      const float v = std::isfinite(row[x]) ? row[x] - static_cast<float>(info.median_level_adu) : 0.0f;
      sum2 += static_cast<double>(v) * v, ++n;
      row[x] = dark ? v + dark[x] : v;
    }
  }
  info.pattern_rms_adu = std::sqrt(sum2 / std::max<long long>(1, n));
  info.description = (dark_text.empty() ? "" : dark_text + " + ") +
                     fmt::format("series median of {} frames less its level {:.2f} ADU", used.size(), info.median_level_adu);
  median->metadata()["FIXED_PATTERN"] = info.description;
  out.pattern = std::move(median);
  return out;
}

}  // namespace starcal::pipeline
