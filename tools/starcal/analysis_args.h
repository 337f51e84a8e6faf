#pragma once
// Options of the series analyses (docs/analyses.md) shared by `starcal analyse` and `starcal run`,
// and their printed summary.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "starcal/analysis/analyses.h"

namespace starcal::cli {

struct AnalysisArgs {
  std::string grid = "20x20";       // field-fill grid COLSxROWS
  std::string focal_model = "auto";  // f(T): linear, quadratic, auto
  std::string classes = "BAFGKM";    // spectral classes analysed
  std::string design_grid;           // design distortion CSV; empty: skipped
  int min_points = 400, class_degree = 1, class_min_stars = 30;
  double target_kf = 0.99;
  double colour_max_p = 1e-3;              // colour term enters the model below this p-value
  long long selection_search_nodes = analysis::SelectionOptions().search_node_limit;  // exact search budget
  bool no_series_maps = false;
};

// Adds --grid, --target-kf, --min-points, --focal-model, --class-degree, --class-min-stars,
// --classes, --design-grid, --no-series-maps to `sub`.
void AddAnalysisArgs(CLI::App* sub, AnalysisArgs* args);

// The analyses' options; distortion_degree is that of the per-series fits. Throws OptionsError
// when invalid.
analysis::AnalysisOptions MakeAnalysisOptions(const AnalysisArgs& args, int distortion_degree);

// The options as recorded in the outputs' provenance.
void AddAnalysisArgsJson(const AnalysisArgs& args, nlohmann::json* options);

// One status line per analysis of `outcome` (written into <out>/analysis) and the temperature model.
void PrintAnalysesSummary(const analysis::AnalysisOutcome& outcome, const std::string& out);

}  // namespace starcal::cli
