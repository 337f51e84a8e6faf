#pragma once
// Test helpers of the robustness tests: run the starcal binary, list and compare output files.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace starcal::robust_testing {

// Path of the starcal executable of this build.
std::string StarcalBinary();
// True when the Stellarium star files of the default catalogue are installed.
bool DefaultCatalogueInstalled();
// A fresh scratch folder, removed at exit.
std::string ScratchFolder(const std::string& name);

// A started starcal process.
struct Child {
  int pid = -1;
  std::string stderr_path;
};
// Starts `starcal args...` with stdout and stderr sent to files in `log_dir`.
Child StartStarcal(const std::vector<std::string>& args, const std::string& log_dir, long max_file_bytes = 0);
// Waits for the process; returns its exit code (128 + signal when killed).
int Wait(const Child& child);
// Runs to completion; returns the exit code.
int RunStarcal(const std::vector<std::string>& args, const std::string& log_dir, std::string* stderr_text = nullptr);

// Regular files below `folder` (relative paths, sorted), hidden folders included.
std::vector<std::string> ListFiles(const std::string& folder);
// Whole file content.
std::string Slurp(const std::string& path);
// calibration.json without the keys that legitimately differ between runs (provenance, timing).
nlohmann::json ComparableCalibration(const std::string& path);
// frames.csv text without its identification_ms column (wall time, legitimately differs between runs).
std::string ComparableFramesCsv(const std::string& path);
// Simulates a small series (tetra3 preset, `stars` per frame) into `folder` with extra simulate arguments.
void SimulateSmallSeries(const std::string& folder, int frames, int stars, const std::vector<std::string>& extra = {});

}  // namespace starcal::robust_testing
