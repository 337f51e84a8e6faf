// libFuzzer target for `starcal report` (report::WriteReport): its run-folder reader
// (report::ReadReportInputs: calibration.json, frames.csv, stars.csv, accuracy.json,
// analysis/*.csv and *.json) and everything the report draws from what it read. The input
// replaces one file of a scratch run folder (tmpfs) whose other files are the valid ones of
// fuzz/report_run_folder.h; the report is written with a stand-in for plotly.min.js.
//
// Input layout: one line naming the file (a path of ReportRunFolder(), e.g. "stars.csv" or
// "analysis/temperature_frames.csv"; any other name: input ignored), then the file's bytes.
//
// Contract: every failure is a starcal::Error with a non-empty message (nlohmann's and the
// standard library's exceptions are findings); inputs that read have each star's frame_index
// pointing at the frame of its frame_id (or -1) and the analysis files sorted by name; a
// report that is written is not empty.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "fuzz_support.h"
#include "report_run_folder.h"
#include "starcal/core/error.h"
#include "starcal/report/report.h"
#include "starcal/report/report_inputs.h"

namespace {

using namespace starcal;

void CheckMessage(const Error& e) {
  if (e.what()[0] == '\0') std::abort();
}

void CheckInputs(const report::ReportInputs& in) {
  for (const report::StarRow& s : in.stars) {
    if (s.frame_index < -1 || s.frame_index >= static_cast<int>(in.frames.size())) std::abort();
    if (s.frame_index >= 0 && in.frames[s.frame_index].frame_id != s.frame_id) std::abort();
  }
  for (size_t k = 1; k < in.analysis.size(); ++k)
    if (!(in.analysis[k - 1].name < in.analysis[k].name)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const auto files = fuzz::ReportRunFolder();
  static const std::string dir = fuzz::ScratchPath("_report");
  static const std::string plotly = fuzz::ScratchPath(".plotly.js");
  static const bool ready = [] {
    std::filesystem::create_directories(dir + "/analysis");
    const std::string stub = "/* stand-in for plotly.min.js */\n";
    bool ok = fuzz::WriteInput(plotly, reinterpret_cast<const uint8_t*>(stub.data()), stub.size());
    for (const auto& [name, text] : files)
      ok = ok && fuzz::WriteInput(dir + "/" + name, reinterpret_cast<const uint8_t*>(text.data()), text.size());
    return ok;
  }();
  if (!ready) return 0;
  const uint8_t* newline = static_cast<const uint8_t*>(std::memchr(data, '\n', size));
  if (newline == nullptr) return 0;
  const std::string name(reinterpret_cast<const char*>(data), newline - data);
  const std::string* fixed = nullptr;
  for (const auto& [n, text] : files)
    if (n == name) fixed = &text;
  if (fixed == nullptr) return 0;
  const std::string path = dir + "/" + name;
  if (fuzz::WriteInput(path, newline + 1, size - (newline + 1 - data))) {
    try {
      CheckInputs(report::ReadReportInputs(dir));
    } catch (const Error& e) {
      CheckMessage(e);
    }
    try {
      report::ReportOptions options;
      options.plotly_js_path = plotly;
      // Coarser grids than the defaults: the same code, less time per input.
      options.distortion_cols = 9;
      options.distortion_rows = 7;
      options.vector_cells_x = 4;
      options.vector_cells_y = 3;
      options.fill_cells_x = 5;
      options.fill_cells_y = 4;
      if (report::WriteReport(dir, options).bytes == 0) std::abort();
    } catch (const Error& e) {
      CheckMessage(e);
    }
  }
  if (!fuzz::WriteInput(path, reinterpret_cast<const uint8_t*>(fixed->data()), fixed->size())) std::abort();
  return 0;
}
