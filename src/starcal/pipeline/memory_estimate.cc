#include "starcal/pipeline/memory_estimate.h"

#include <algorithm>
#include <fstream>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/core/memory_info.h"

namespace starcal::pipeline {
namespace {

constexpr int64_t kBaseBytes = 64LL << 20;         // the process, catalogue, libraries
constexpr int64_t kBytesPerObservation = 340;      // per star observation, all stages (measured 200-240 calibrate, 320 run)
constexpr int64_t kCsvBytesPerRow = 100;
constexpr int64_t kImageStarsGuess = 300;


// Bytes per row of the detections CSV at `path` (its size over its line count, the header
// included), or kCsvBytesPerRow when it cannot be read.
double CsvBytesPerRow(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return kCsvBytesPerRow;
  int64_t bytes = 0, lines = 0;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    const std::streamsize got = in.gcount();
    bytes += got;
    lines += std::count(buffer, buffer + got, '\n');
    if (bytes > (64 << 20)) break;  // enough to know the row size
  }
  return lines > 1 ? static_cast<double>(bytes) / static_cast<double>(lines) : kCsvBytesPerRow;
}

}  // namespace

MemoryEstimate EstimateRunMemory(const series::Manifest& m) {
  MemoryEstimate e;
  e.frames = static_cast<int>(m.frames.size());
  double bytes_per_row = 0;  // measured on the first CSV, applied to the sizes of the others
  for (const series::FrameSpec& f : m.frames) {
    if (f.detections) {
      e.star_observations += static_cast<int64_t>(f.detections->size());
    } else if (!f.detections_path.empty()) {
      std::error_code ec;
      const auto bytes = std::filesystem::file_size(f.detections_path, ec);
      if (bytes_per_row == 0) bytes_per_row = CsvBytesPerRow(f.detections_path);
      e.star_observations +=
          ec ? kImageStarsGuess : std::max<int64_t>(1, static_cast<int64_t>(static_cast<double>(bytes) / bytes_per_row) - 1);
    } else {
      e.star_observations += kImageStarsGuess;
    }
  }
  e.peak_bytes = kBaseBytes + kBytesPerObservation * e.star_observations;
  return e;
}

void CheckRunMemory(const series::Manifest& m, int64_t budget_bytes) {
  if (budget_bytes < 0) return;
  const bool available = budget_bytes == 0;
  if (available) {
    const std::optional<int64_t> free_bytes = AvailableMemoryBytes();
    if (!free_bytes) return;
    budget_bytes = *free_bytes;
  }
  const MemoryEstimate e = EstimateRunMemory(m);
  if (e.peak_bytes <= budget_bytes) return;
  const auto gb = [](int64_t bytes) {  // two decimals below 10 GB
    return fmt::format(bytes < 10'000'000'000LL ? "{:.2f}" : "{:.1f}", bytes / 1e9);
  };
  throw InputError(m.path, fmt::format("calibrating {} frames (~{} stars) needs about {} GB, more than the {} GB {}; "
                                       "calibrate a subset, or shards of the frames (docs/calibration.md, Shards)",
                                       e.frames, e.star_observations, gb(e.peak_bytes), gb(budget_bytes),
                                       available ? "available" : "allowed"));
}

}  // namespace starcal::pipeline
