// Writes the inputs of scripts/compare_sextractor.py: rendered OG-VT frames (16-bit FITS) with
// their truth, the real tetra3 frames converted to FITS, and starcal's detections of each with
// the single-core CPU time of DetectStars (best of a few runs on the image in memory).
//   detect_compare_tool OUT_DIR [FRAMES] [TETRA3_DIR]
// Timing mode, one process per run as source-extractor is one process per run (the script runs
// both side by side): reads the FITS (ReadImage), detects once on one core, writes the
// detections to CSV and prints one line "read_wall_ms,detect_wall_ms,detect_cpu_ms,stars".
//   detect_compare_tool --time FITS CSV [FWHM_PX] [GAIN_E_PER_ADU]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "starcal/detect/detect.h"
#include "starcal/image/image_io.h"
#include "starcal/image/render.h"
#include "ogvt_frame.h"

namespace {

using namespace starcal;

// Shortest text that reads back to the same double.
std::string fmt_double(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

// CPU time of this thread (s).
double CpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// Monotonic wall time (s).
double WallSeconds() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

void WriteDetections(const std::vector<detect::Detection>& found, const std::string& csv_path) {
  std::ofstream out(csv_path);
  out << "x_px,y_px,flux,snr,fwhm_px,sigma_px,flags\n";
  for (const auto& d : found) {
    out << fmt_double(d.x_px) << ',' << fmt_double(d.y_px) << ',' << d.flux << ',' << d.snr << ',' << d.fwhm_px << ','
        << d.sigma_px << ',' << d.flags << '\n';
  }
}

// Detects `repeats` times; writes the detections and returns the best CPU time (ms).
double DetectAndWrite(const image::Image& frame, const detect::DetectOptions& options, const std::string& csv_path,
                      int repeats) {
  double best_ms = 1e30;
  std::vector<detect::Detection> found;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = CpuSeconds();
    found = detect::DetectStars(frame, options, nullptr);
    best_ms = std::min(best_ms, (CpuSeconds() - t0) * 1e3);
  }
  WriteDetections(found, csv_path);
  return best_ms;
}

// --time FITS CSV [FWHM_PX] [GAIN_E_PER_ADU]: see the file comment.
int TimeOneFrame(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: detect_compare_tool --time FITS CSV [FWHM_PX] [GAIN_E_PER_ADU]\n");
    return 2;
  }
  detect::DetectOptions options;
  options.fwhm_guess_px = argc > 4 ? std::atof(argv[4]) : 2.0;
  options.gain_e_per_adu = argc > 5 ? std::atof(argv[5]) : 0.0;
  try {
    const double t0 = WallSeconds();
    const image::Image frame = image::ReadImage(argv[2]);
    const double t1 = WallSeconds(), c1 = CpuSeconds();
    const std::vector<detect::Detection> found = detect::DetectStars(frame, options, nullptr);
    const double t2 = WallSeconds(), c2 = CpuSeconds();
    WriteDetections(found, argv[3]);
    std::printf("%.3f,%.3f,%.3f,%zu\n", (t1 - t0) * 1e3, (t2 - t1) * 1e3, (c2 - c1) * 1e3, found.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--time") return TimeOneFrame(argc, argv);
  if (argc < 2) {
    std::fprintf(stderr, "usage: detect_compare_tool OUT_DIR [FRAMES] [TETRA3_DIR]\n");
    return 2;
  }
  const std::string out_dir = argv[1];
  const int frames = argc > 2 ? std::atoi(argv[2]) : 3;
  const std::string tetra3 = argc > 3 ? argv[3] : "";
  std::filesystem::create_directories(out_dir);
  std::ofstream timing(out_dir + "/starcal_timing.csv");
  timing << "frame,detect_cpu_ms,stars\n";
  for (int f = 0; f < frames; ++f) {
    const image::RenderOptions o = bench::OgvtCamera(1000 + f);
    const std::vector<image::RenderStar> stars = bench::RandomStars(77 + f, 2e5, 7.5);
    const image::Image frame = image::RenderStarImage(stars, o);
    const std::string name = "sim" + std::to_string(f);
    image::WriteFits16(out_dir + "/" + name + ".fits", frame);
    std::ofstream truth(out_dir + "/" + name + "_truth.csv");
    truth << "x_px,y_px,flux_e\n";
    for (const auto& s : stars) truth << fmt_double(s.x_px) << ',' << fmt_double(s.y_px) << ',' << s.flux_e << '\n';
    detect::DetectOptions options;
    options.fwhm_guess_px = 2.0;
    options.gain_e_per_adu = 1.0;
    const double ms = DetectAndWrite(frame, options, out_dir + "/" + name + "_starcal.csv", 5);
    timing << name << ',' << ms << ",\n";
    std::printf("%s: DetectStars %.1f ms CPU\n", name.c_str(), ms);
  }
  if (!tetra3.empty() && std::filesystem::exists(tetra3)) {
    for (const auto& entry : std::filesystem::directory_iterator(tetra3)) {
      if (entry.path().extension() != ".tiff") continue;
      const image::Image frame = image::ReadImage(entry.path().string());
      const std::string name = "real_" + entry.path().stem().string();
      image::WriteFits16(out_dir + "/" + name + ".fits", frame);
      detect::DetectOptions options;
      options.fwhm_guess_px = 2.5;
      const double ms = DetectAndWrite(frame, options, out_dir + "/" + name + "_starcal.csv", 3);
      timing << name << ',' << ms << ",\n";
    }
  }
  return 0;
}
