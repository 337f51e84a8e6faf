// Lost-in-space with no focal length (issue 16): three simulated cameras of ~5, 12 and 40 deg
// horizontal field, identified with the focal range of a 2..60 deg field over the scale-band
// databases (identify/pattern_bands.h). Prints, per camera: identified fraction, wrong answers
// (boresight against the simulation truth), median / p99 / max time per frame, lookups and
// hypotheses; and the band databases' build time, size and the process's peak memory. Frames:
// 10 % false stars, and on 20 % of them 30 bright extended blobs (lis_sky_helper.h).
// A timed program (not Google Benchmark: one pass over many frames is the measurement).
//   bench_lis_no_focal [frames per camera = 1000] [seed = 16] [scale_step_ratio_error] [camera 0|1|2]
//                      [series = 0|1: frames after the first identified searched near its f first]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "lis_campaign.h"
#include "starcal/core/units.h"
#include "starcal/identify/pattern_bands.h"

namespace starcal::identify::testing {
namespace {

struct BenchCamera {
  const char* name;
  LisCamera camera;           // true geometry (nominal f = truth)
  double faintest_imaged;     // V of the faintest star detected
};

LisCamera Camera(int width, int height, double pitch_um, double focal_mm) {
  LisCamera c;
  c.width_px = width;
  c.height_px = height;
  c.pixel_pitch_um = pitch_um;
  c.focal_length_mm = focal_mm;
  return c;
}

double HorizontalFovDeg(const LisCamera& c) {
  return 2.0 * std::atan(0.5 * c.width_px * c.pixel_pitch_um * 1e-3 / c.focal_length_mm) * kRadToDeg;
}

long PeakRssKb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

int Main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 1000;
  const uint32_t seed = argc > 2 ? static_cast<uint32_t>(std::atoi(argv[2])) : 16u;
  const std::vector<catalog::CatalogStar> catalogue = StellariumStars(9.0, false);  // the pipeline's default
  const std::vector<catalog::CatalogStar> sky = StellariumStars(9.0, true);         // + non-HIP, multiples
  if (catalogue.empty()) {
    std::printf("Stellarium star files absent\n");
    return 0;
  }
  std::printf("catalogue: %zu HIP stars (V <= 9), sky: %zu records; peak RSS %.0f MB\n",
              catalogue.size(), sky.size(), PeakRssKb() / 1024.0);
  const double epoch = 2025.0;

  LisCamera search = Camera(0, 0, 0, 0);  // set per camera (sensor) below
  const BenchCamera cameras[] = {
      {"5 deg: 2048x1536, 5.5 um, 129 mm", Camera(2048, 1536, 5.5, 129.0), 9.0},
      {"12 deg: 1024x768, 6.9 um, 33.6 mm", Camera(1024, 768, 6.9, 33.6), 8.0},
      {"40 deg: 1280x960, 4.8 um, 8.44 mm", Camera(1280, 960, 4.8, 8.44), 6.5},
  };
  // The bench's own cache folder: the first camera builds the bands, the others read them.
  const std::string cache_dir = std::string(STARCAL_BINARY_DIR) + "/bench-pattern-cache";
  PatternBandOptions band_options;
  band_options.epoch_jyear = epoch;
  const int only = argc > 4 ? std::atoi(argv[4]) : -1;  // one camera (0, 1, 2) or all
  for (int which = 0; which < 3; ++which) {
    if (only >= 0 && which != only) continue;
    const BenchCamera& bc = cameras[which];
    search = bc.camera;
    search.focal_length_mm = 0.0;
    SetFocalRangeFromHorizontalFov(2.0, 60.0, &search);
    const double half_short_mm = 0.5 * std::min(search.width_px, search.height_px) * search.pixel_pitch_um * 1e-3;
    const double min_fov = 2.0 * std::atan(half_short_mm / search.focal_max_mm) * kRadToDeg;
    const double max_fov = 2.0 * std::atan(half_short_mm / search.focal_min_mm) * kRadToDeg;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<PatternDatabase> bands;
    size_t patterns = 0, file_bytes = 0;
    int cached = 0;
    for (const PatternDatabaseOptions& o : PatternBandLadder(catalogue, min_fov, max_fov, band_options)) {
      bool from_cache = false;
      bands.push_back(LoadOrBuildPatternDatabase(catalogue, o, cache_dir, nullptr, &from_cache));
      cached += from_cache;
    }
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<const PatternDatabase*> view;
    std::printf("\n%s (%.1f deg wide); search f %.2f..%.1f mm (2..60 deg), %zu bands %s in %.1f s\n",
                bc.name, HorizontalFovDeg(bc.camera), search.focal_min_mm, search.focal_max_mm,
                bands.size(), cached == static_cast<int>(bands.size()) ? "read from the cache" : "built (and cached)",
                build_s);
    for (const PatternDatabase& db : bands) {
      view.push_back(&db);
      const std::string path = std::string(STARCAL_BINARY_DIR) + "/bench_lis_band.lisdb";
      db.Save(path);
      std::ifstream file(path, std::ios::binary | std::ios::ate);
      file_bytes += static_cast<size_t>(file.tellg());
      patterns += db.patterns().size();
      std::printf("  band %6.2f deg: V <= %.2f, %7zu stars, %8zu patterns, %.1f MB\n",
                  db.options().pattern_fov_deg, db.options().max_magnitude, db.stars().size(),
                  db.patterns().size(), static_cast<double>(file.tellg()) / 1e6);
    }
    std::printf("  total %zu patterns, %.1f MB on disk; peak RSS %.0f MB\n", patterns, file_bytes / 1e6,
                PeakRssKb() / 1024.0);
    FrameNoise noise;
    noise.max_magnitude = bc.faintest_imaged;
    noise.false_fraction = 0.10;
    noise.bright_blob_frame_fraction = 0.20;  // 30 bright extended blobs on 20 % of the frames
    LisOptions lis_options;
    if (argc > 3) lis_options.scale_step_ratio_error = std::atof(argv[3]);
    const bool series = argc > 5 && std::atoi(argv[5]) != 0;
    const CampaignStats s =
        RunCampaign(sky, bc.camera, search, view, lis_options, noise, 0.0, frames, seed, epoch, series);
    if (series) std::printf("  series: %d of %d identified frames within +-2 %% of the first one's f\n",
                            s.within_focal_prior, s.identified);
    std::vector<double> t = s.times_ms;
    std::sort(t.begin(), t.end());
    std::printf("  %d frames: %d identified (%.2f %%), %d wrong, %d / %d wrong matches; "
                "median %.2f ms, p99 %.1f ms, max %.1f ms; max f error %.3f %%\n",
                s.frames, s.identified, 100.0 * s.Rate(), s.wrong, s.wrong_matches, s.matches,
                s.PercentileMs(0.5), s.PercentileMs(0.99), t.empty() ? 0.0 : t.back(),
                100.0 * s.max_focal_error_fraction);
    std::printf("  CPU time per frame: median %.2f ms, p99 %.1f ms\n", s.CpuPercentileMs(0.5),
                s.CpuPercentileMs(0.99));
    std::printf("  per identified frame: %.0f lookups, %.1f hypotheses (mean)\n",
                s.identified ? static_cast<double>(s.lookups) / s.identified : 0.0,
                s.identified ? static_cast<double>(s.hypotheses) / s.identified : 0.0);
    for (const std::string& f : s.failures) std::printf("    %s\n", f.c_str());
  }
  std::printf("\npeak RSS %.0f MB\n", PeakRssKb() / 1024.0);
  return 0;
}

}  // namespace
}  // namespace starcal::identify::testing

int main(int argc, char** argv) { return starcal::identify::testing::Main(argc, argv); }
