#pragma once
// Resumption of an interrupted `starcal run`: the identification results of each batch of
// frames are cached as one atomically written JSON file (one fsync per batch) in <out>/.partial/,
// keyed by the manifest's checksum, the options and each frame's input file checksum. A rerun with the same manifest and options
// reuses the cached frames and identifies only the rest; the cache is removed once every output
// is written. Cached doubles are written in shortest round-trip form, so a resumed run gives
// the same numbers as an uninterrupted one.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_io.h"
#include "starcal/catalog/catalog.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

// A per-run cache folder of identification results.
struct ResumeCache {
  std::string folder;  // <out>/.partial
  std::string key;     // "fnv1a64:<hex>" over the manifest checksum and the options JSON
};

// Removes the temporary files "<name>.tmp.<pid>" of atomic writes (core/atomic_file.h) left in
// `folder` by killed processes (the pid no longer runs). Returns the number removed.
int RemoveStaleTemporaries(const std::string& folder);

// Opens (creating) <out_dir>/.partial for this manifest and options. A cache written for another
// manifest or other options is cleared; stale temporaries of a killed run (in <out_dir>
// and the cache) are removed. Throws Error when the folder cannot be created.
ResumeCache OpenResumeCache(const std::string& out_dir, const std::string& manifest_path,
                            const nlohmann::json& options);

// The cached result of frame `frame`, when present, readable, of this cache key and made from
// the same input file (checksum); nullopt otherwise (a damaged file is ignored, not fatal).
std::optional<calibrate::FrameReport> LoadCachedFrame(const ResumeCache& cache,
                                                      const series::FrameSpec& frame);

// Stores one frame's identification result (atomic write of a one-frame batch file).
void StoreCachedFrame(const ResumeCache& cache, const series::FrameSpec& frame,
                      const calibrate::FrameReport& report);

// Removes the cache folder (after the run's outputs are all written).
void RemoveResumeCache(const ResumeCache& cache);

// IdentifyFrames with the cache: cached frames are reused, the others identified in batches of
// `batch_frames` (each batch stored as one file as soon as it is done, so a killed run loses at
// most one batch). The input files are checksummed once, in parallel. `reused` (may be null) gets the number of frames taken from the cache.
// With image frames and options.hot_pixel_map, every image frame is detected again first, cached
// or not (the map is the whole series', so a resumed run equals an uninterrupted one). The
// pattern databases are built or read once for all batches. `outcome` (may be null) gets the
// masks applied and the warnings.
std::vector<calibrate::FrameReport> IdentifyFramesResumable(const series::Manifest& manifest,
                                                            const catalog::Catalog& catalog,
                                                            const IdentifyOptions& options,
                                                            const ResumeCache& cache,
                                                            int batch_frames, int* reused = nullptr,
                                                            const Progress& progress = nullptr,
                                                            IdentifyOutcome* outcome = nullptr);

// JSON of an identification result (no calibration solution), NaN written as null, and back.
nlohmann::json FrameReportToJson(const calibrate::FrameReport& report);
calibrate::FrameReport FrameReportFromJson(const nlohmann::json& json, const std::string& source);

}  // namespace starcal::pipeline
