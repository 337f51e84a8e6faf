#include "common.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/file_checksum.h"

namespace starcal::cli {

ProgressPrinter::ProgressPrinter(std::string label, bool quiet)
    : label_(std::move(label)), quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0) {}

void ProgressPrinter::operator()(int done, int total) {
  if (quiet_ || total <= 0) return;
  const int percent = 100 * done / total;
  if (tty_) {
    if (percent == last_percent_ && done != total) return;
    const int width = 30, filled = width * done / total;
    std::fprintf(stderr, "\r%s [%s%s] %d/%d", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), done, total);
    if (done == total) std::fprintf(stderr, "\n");
  } else {
    if (percent / 25 == last_percent_ / 25 && done != total) return;
    std::fprintf(stderr, "%s: %d/%d\n", label_.c_str(), done, total);
  }
  last_percent_ = percent;
}

nlohmann::json Provenance(const std::vector<std::string>& argv, const nlohmann::json& options,
                          const series::Manifest* manifest) {
  nlohmann::json p;
  p["starcal_version"] = STARCAL_VERSION;
  p["command_line"] = argv;
  p["options"] = options;
  if (manifest) {
    // XXH3-64 of every input file (core/atomic_file.h), hashed on all cores.
    std::vector<std::string> paths = {manifest->path};
    for (const auto& f : manifest->frames) {
      for (const std::string* path : {&f.detections_path, &f.image_path})
        if (!path->empty() && std::filesystem::exists(*path)) paths.push_back(*path);
    }
    const std::vector<std::string> sums = FileChecksums(paths);
    nlohmann::json inputs = nlohmann::json::object();
    for (size_t k = 0; k < paths.size(); ++k) inputs[paths[k]] = sums[k];
    p["input_checksums_xxh3_64"] = inputs;
  }
  return p;
}

catalog::Catalog LoadCatalogFor(const series::Manifest& manifest, bool quiet) {
  catalog::CatalogOptions o;
  o.path = manifest.catalog.path;
  o.format = manifest.catalog.format;
  o.join_path = manifest.catalog.join_path;
  o.max_magnitude = manifest.catalog.max_magnitude;
  catalog::Catalog cat = catalog::Catalog::Load(o);
  if (!quiet) std::fprintf(stderr, "catalogue: %s\n", cat.description().c_str());
  return cat;
}

void WriteFrameTables(const std::string& out_dir, const std::vector<calibrate::FrameReport>& reports,
                      const calibrate::CalibrationResult* result, const std::vector<int>& frame_of_report) {
  WriteFileAtomic(out_dir + "/frames.csv", calibrate::FramesCsv(reports));
  WriteFileAtomic(out_dir + "/stars.csv", calibrate::StarsCsv(reports, result, frame_of_report));
}

std::string IdentificationSummary(const std::vector<calibrate::FrameReport>& reports) {
  std::map<std::string, int> by_status;
  for (const auto& r : reports) ++by_status[r.status];
  std::string s = fmt::format("{} frames:", reports.size());
  for (const auto& [k, v] : by_status) s += fmt::format(" {} {}", v, k);
  return s;
}

std::vector<calibrate::FrameReport> WithCalibrationOutcome(const std::vector<calibrate::FrameReport>& reports,
                                                           const calibrate::CalibrationResult& result,
                                                           const std::vector<int>& frame_of_report) {
  std::vector<calibrate::FrameReport> out = reports;
  for (size_t i = 0; i < out.size(); ++i) {
    const int k = frame_of_report[i];
    if (k < 0) continue;
    out[i].solution = result.frames[k];
    if (!result.frames[k].used) {
      out[i].status = "rejected";
      out[i].reason = result.frames[k].reason;
    }
  }
  return out;
}

}  // namespace starcal::cli
