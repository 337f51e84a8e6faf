#pragma once
// Shared pieces of the starcal subcommands: output folder, provenance, progress, errors.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_io.h"
#include "starcal/catalog/catalog.h"
#include "starcal/series/manifest.h"

namespace starcal::cli {

// Progress on a terminal (a bar), plain lines otherwise; silent with quiet.
class ProgressPrinter {
 public:
  ProgressPrinter(std::string label, bool quiet);
  void operator()(int done, int total);

 private:
  std::string label_;
  bool quiet_, tty_;
  int last_percent_ = -1;
};

// Provenance block of every output: version, command line, resolved options, input checksums.
nlohmann::json Provenance(const std::vector<std::string>& argv, const nlohmann::json& options,
                          const series::Manifest* manifest);

// Loads the manifest's catalogue (with cache); prints what it loaded unless quiet.
catalog::Catalog LoadCatalogFor(const series::Manifest& manifest, bool quiet);

// Writes frames.csv and stars.csv of identification (and calibration, when given).
void WriteFrameTables(const std::string& out_dir, const std::vector<calibrate::FrameReport>& reports,
                      const calibrate::CalibrationResult* result, const std::vector<int>& frame_of_report);

// Human summary of identification outcomes ("72 frames: 72 identified").
std::string IdentificationSummary(const std::vector<calibrate::FrameReport>& reports);

}  // namespace starcal::cli
