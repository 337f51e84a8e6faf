#pragma once
// Shared pieces of the starcal subcommands: output folder, provenance, progress, errors.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_io.h"
#include "starcal/catalog/catalog.h"
#include "starcal/core/error.h"
#include "starcal/series/manifest.h"

namespace starcal::cli {

// Nothing could be identified: no frame of the input gave a usable result (exit code 3).
class NothingIdentifiedError : public SolveError {
 public:
  using SolveError::SolveError;
};

// Adds --lenient (unknown manifest keys are warnings) to a command that reads a manifest.
void AddLenientFlag(CLI::App* sub);
// Reads a manifest as the command line asks (--lenient), printing its warnings on stderr.
series::Manifest ReadManifestForCommand(const std::string& path);

// CLI11 validator of an input file option: CheckInputFile's one-line reason ("symlink loop",
// "is a FIFO, not a regular file", ...) or "" when the file can be read.
std::string CheckReadableFile(const std::string& path);

// CLI11 validator of --truth: the file must be a truth.json that sim::ReadTruth reads, so a
// bad one is an error before any work.
std::string CheckTruthFile(const std::string& path);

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
                      const calibrate::CalibrationResult* result, const std::vector<int>& frame_of_report,
                      const std::vector<calibrate::CalibrationFrame>* calibration_frames = nullptr);

// Throws unless at least one frame was identified (status "ok"): InputError(manifest) when no
// frame could be read at all (exit 1), else NothingIdentifiedError (exit 3); the message gives
// the count and the first frame's reason, in one line.
void RequireIdentifiedFrame(const std::vector<calibrate::FrameReport>& reports, const std::string& manifest_path);

// One line per frame of identification: outcome, how (hint or lost-in-space), matched stars,
// fitted focal length, parity, false-match probability and time; the reason when not identified.
std::string FrameIdentificationLine(const calibrate::FrameReport& report);

// Human summary of identification outcomes ("72 frames: 72 identified").
std::string IdentificationSummary(const std::vector<calibrate::FrameReport>& reports);

}  // namespace starcal::cli
