#include "common.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"
#include "starcal/sim/simulator.h"
#include "starcal/core/file_checksum.h"

namespace starcal::cli {

namespace {
series::ManifestOptions g_manifest_options;  // one command runs per process
}  // namespace

void AddLenientFlag(CLI::App* sub) {
  sub->add_flag("--lenient", g_manifest_options.lenient,
                "Unknown manifest keys are warnings, not errors (keys that conflict stay errors)");
}

series::Manifest ReadManifestForCommand(const std::string& path) {
  series::Manifest m = series::ReadManifest(path, g_manifest_options);
  for (const std::string& w : m.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return m;
}

std::string CheckReadableFile(const std::string& path) {
  try {
    CheckInputFile(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string CheckTruthFile(const std::string& path) {
  try {
    sim::ReadTruth(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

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
  if (!quiet) std::printf("catalogue: %s\n", cat.description().c_str());
  return cat;
}

void WriteFrameTables(const std::string& out_dir, const std::vector<calibrate::FrameReport>& reports,
                      const calibrate::CalibrationResult* result, const std::vector<int>& frame_of_report,
                      const std::vector<calibrate::CalibrationFrame>* calibration_frames) {
  WriteFileAtomic(out_dir + "/frames.csv", calibrate::FramesCsv(reports, calibration_frames, frame_of_report));
  calibrate::WriteStarsCsv(out_dir + "/stars.csv", reports, result, frame_of_report, calibration_frames);
}

void RequireIdentifiedFrame(const std::vector<calibrate::FrameReport>& reports, const std::string& manifest_path) {
  if (reports.empty() || std::any_of(reports.begin(), reports.end(), [](const auto& r) { return r.status == calibrate::FrameStatus::kOk; }))
    return;
  const bool unreadable = std::all_of(reports.begin(), reports.end(), [](const auto& r) { return r.status == calibrate::FrameStatus::kUnreadable; });
  const auto& first = reports.front();
  const std::string why = fmt::format("no frame {} ({} frames; first: frame {}: {}: {})",
                                      unreadable ? "could be read" : "could be identified", reports.size(),
                                      first.frame_id, calibrate::FrameStatusName(first.status), first.reason);
  if (unreadable) throw InputError(manifest_path, why);
  throw NothingIdentifiedError(manifest_path + ": " + why);
}

std::string FrameIdentificationLine(const calibrate::FrameReport& r) {
  const std::string time = std::isfinite(r.identification_ms) ? fmt::format(", {:.1f} ms", r.identification_ms) : "";
  std::string line = fmt::format("frame {}: {}", r.frame_id, calibrate::FrameStatusName(r.status));
  if (r.identification.ok)
    line += fmt::format(" by {}, {} stars, f {:.4f} mm, parity {}, false-match probability {:.1e}{}",
                        r.identified_by.empty() ? "?" : r.identified_by, r.identification.stars.size(),
                        r.identification.focal_length_mm, ParityName(r.parity), r.false_match_probability, time);
  else
    line += time;
  if (!r.reason.empty()) line += ": " + r.reason;
  else if (!r.hint_note.empty()) line += " (" + r.hint_note + ")";
  return line;
}

std::string IdentificationSummary(const std::vector<calibrate::FrameReport>& reports) {
  std::map<std::string, int> by_status;
  for (const auto& r : reports) ++by_status[calibrate::FrameStatusName(r.status)];
  std::string s = fmt::format("{} frames:", reports.size());
  for (const auto& [k, v] : by_status) s += fmt::format(" {} {}", v, k);
  return s;
}

}  // namespace starcal::cli
