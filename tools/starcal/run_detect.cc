// starcal detect: find and centroid the stars of every image frame of a manifest, in parallel.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "commands.h"
#include "common.h"
#include "detect_args.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/detect/detect.h"
#include "starcal/pipeline/detect_frames.h"

namespace starcal::cli {

Command AddDetect(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "detect", "Detect stars on every image frame: frames/<id>.csv, detect.json and a manifest.json of the CSVs");
  struct Args {
    std::string manifest, out, centroid = "psf";
    int threads = 0;
    DetectionArgs detection;
    int max_stars = 0;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("manifest", a->manifest, "Series manifest (JSON)")->required();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--threads", a->threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  sub->add_option("--centroid", a->centroid,
                  "psf (2-D Gaussian fit), windowed (Gaussian-weighted moment) or moment (the paper's thresholded first moment)")
      ->check(CLI::IsMember({"psf", "windowed", "moment"}))->capture_default_str();
  AddDetectionArgs(sub, &a->detection);
  sub->add_option("--max-stars", a->max_stars, "Keep at most this many stars per frame (0 = all)")
      ->check(CLI::Range(0, 1000000))->capture_default_str();
  sub->add_flag("--quiet", a->quiet, "No progress output");
  Runner run = [a]() {
    const series::Manifest m = ReadManifestForCommand(a->manifest);
    pipeline::DetectFramesOptions o;
    o.num_threads = a->threads;
    o.detect = a->detection.options;
    o.detect.centroid = a->centroid == "psf"        ? detect::CentroidMethod::kPsfFit
                        : a->centroid == "windowed" ? detect::CentroidMethod::kWindowed
                                                    : detect::CentroidMethod::kFirstMoment;
    o.detect.max_stars = a->max_stars;
    o.hot_pixel_map = !a->detection.no_hot_pixel_map;
    o.fixed_pattern = FixedPatternOptionsOf(a->detection);
    std::string why;
    if (!o.IsValid(&why)) throw OptionsError("detect: " + why);
    ProgressPrinter progress("detect", a->quiet);
    pipeline::SeriesMasks masks;
    const auto frames = pipeline::DetectFrames(m, o, a->out, std::ref(progress), &masks);
    nlohmann::json options = {{"threads", a->threads},
                              {"centroid", detect::CentroidMethodName(o.detect.centroid)},
                              {"max_stars", a->max_stars}};
    options.update(DetectionArgsJson(a->detection));
    nlohmann::json summary = pipeline::DetectionSummaryJson(frames, &masks);
    summary["provenance"] = Provenance(CommandLine(), options, &m);
    const series::Manifest detected = pipeline::DetectedManifest(m, frames);
    const std::string abs_out = std::filesystem::absolute(a->out).lexically_normal().string();
    if (detected.frames.empty()) {  // nothing is written; one line: the first frame's reason
      const auto& first = frames.front();
      const bool all_unreadable = std::all_of(frames.begin(), frames.end(), [](const auto& f) { return f.status == "unreadable"; });
      const std::string why = fmt::format("no usable frame ({} of {} unreadable; first: frame {}: {})",
                                          summary["frames_unreadable"].get<int>(), frames.size(), first.frame_id, first.reason);
      if (all_unreadable) throw InputError(m.path, why);
      throw NothingIdentifiedError(m.path + ": " + why);
    }
    for (const auto& f : frames)
      if (f.status != "ok") std::fprintf(stderr, "skipped frame %s (%s): %s\n", f.frame_id.c_str(), f.status.c_str(), f.reason.c_str());
    summary["manifest"] = abs_out + "/manifest.json";
    WriteFileAtomic(a->out + "/manifest.json", series::ManifestToJson(detected, abs_out).dump(2) + "\n");
    WriteFileAtomic(a->out + "/detect.json", summary.dump(2) + "\n");
    std::printf("detected %d of %zu frames (%d unusable, %d unreadable), %.1f stars per frame -> %s/manifest.json\n",
                summary["frames_ok"].get<int>(), frames.size(), summary["frames_unusable"].get<int>(),
                summary["frames_unreadable"].get<int>(), summary["stars_per_ok_frame"].get<double>(), a->out.c_str());
    if (o.hot_pixel_map || masks.given_mask_pixels > 0)
      std::printf("%s\n", pipeline::SeriesMasksLine(masks).c_str());
    if (!masks.fixed_pattern.description.empty())
      std::printf("subtracted from every frame before detection: %s\n", masks.fixed_pattern.description.c_str());
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
