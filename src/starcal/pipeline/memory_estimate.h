#pragma once
// What calibrating a series will need in memory, estimated before any work, so that a series too
// large for the machine is refused up front with the memory it would need (issue 18) instead of
// being killed hours later. Model (docs/performance.md): peak = 64 MiB + 340 bytes per star
// observation, above the peak RSS of `starcal calibrate` (model selection included) and of
// `starcal run` (analyses, report) on simulated OG-VT series of ~280-300 stars per frame:
// calibrate 190 MB at 2000 frames, 1379 MB at 20,000, 5549 MB at 100,000 (27.7 M stars); run
// 1842 MB at 20,000 (the model gives 262, 1950 and 9476 MB).
#include <cstdint>
#include <string>

#include "starcal/series/manifest.h"

namespace starcal::pipeline {

struct MemoryEstimate {
  int frames = 0;
  int64_t star_observations = 0;  // stars over all frames (estimated where not yet read)
  int64_t peak_bytes = 0;         // the calibration's estimated peak memory
};

// Stars per frame: the detections' count when in memory, a CSV's size over the bytes per row of
// the manifest's first CSV (its lines counted), 300 for an image (not yet detected).
MemoryEstimate EstimateRunMemory(const series::Manifest& manifest);

// Throws InputError(manifest) when the estimate exceeds budget_bytes (0 = the memory available
// now, AvailableMemoryBytes(); no check when that is unknown or budget_bytes < 0), naming the
// memory needed and the budget.
void CheckRunMemory(const series::Manifest& manifest, int64_t budget_bytes = 0);

}  // namespace starcal::pipeline
