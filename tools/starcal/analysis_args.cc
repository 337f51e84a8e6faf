#include "analysis_args.h"
#include "step_progress.h"

#include <cstdio>
#include <map>

#include "starcal/analysis/distortion_maps.h"
#include "starcal/core/error.h"

namespace starcal::cli {

namespace {

analysis::FillGrid ParseGrid(const std::string& text) {
  analysis::FillGrid g;
  char x = 0;
  int used = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%n", &g.cols, &x, &g.rows, &used) != 3 || (x != 'x' && x != 'X') ||
      used != static_cast<int>(text.size()))
    throw OptionsError("--grid must look like 20x20, not '" + text + "'");
  if (g.cols < 1 || g.rows < 1 || g.cols > 1000 || g.rows > 1000)
    throw OptionsError("--grid " + text + ": columns and rows must be in [1, 1000]");
  return g;
}

// CLI11 validators: checked while the command line is parsed, before any work (exit code 2).
std::string CheckGrid(const std::string& text) {
  try {
    ParseGrid(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
std::string CheckDesignGrid(const std::string& path) {
  try {
    analysis::ReadDesignGrid(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

void AddAnalysisArgs(CLI::App* sub, AnalysisArgs* a) {
  sub->add_option("--grid", a->grid, "Field-fill grid, COLSxROWS")->check(CheckGrid)->capture_default_str();
  sub->add_option("--target-kf", a->target_kf, "Field fill the frame selection must reach")
      ->check(CLI::Range(0.01, 1.0))->capture_default_str();
  sub->add_option("--min-points", a->min_points, "Identified stars the frame selection must hold")
      ->check(CLI::Range(0, 100000000))->capture_default_str();
  sub->add_option("--focal-model", a->focal_model, "f(T): linear, quadratic or auto")
      ->check(CLI::IsMember({"auto", "linear", "quadratic"}))->capture_default_str();
  sub->add_option("--class-degree", a->class_degree, "Degree of the per-spectral-class residual fields")
      ->check(CLI::Range(0, 5))->capture_default_str();
  sub->add_option("--class-min-stars", a->class_min_stars, "Classes with fewer used stars are skipped")
      ->check(CLI::Range(1, 100000000))->capture_default_str();
  sub->add_option("--classes", a->classes, "Spectral classes analysed")->capture_default_str();
  sub->add_option("--design-grid", a->design_grid, "Design distortion CSV x_px,y_px,dx_um,dy_um")->check(CheckDesignGrid);
  sub->add_option("--colour-max-p", a->colour_max_p,
                  "Colour term (per spectral class) enters the model when the chi-square test's p is below this")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  sub->add_option("--selection-search-nodes", a->selection_search_nodes,
                  "Node budget of the exact search proving the frame selection minimal (greedy result beyond it)")
      ->check(CLI::Range(0LL, 1000000000LL))->capture_default_str();
  sub->add_flag("--no-series-maps", a->no_series_maps, "Skip the per-series calibrations of the temperature maps");
}

analysis::AnalysisOptions MakeAnalysisOptions(const AnalysisArgs& a, int distortion_degree) {
  analysis::AnalysisOptions ao;
  ao.fill_grid = ParseGrid(a.grid);
  ao.selection.target_fill = a.target_kf;
  ao.selection.min_points = a.min_points;
  ao.selection.search_node_limit = a.selection_search_nodes;
  ao.classes.colour_max_p_value = a.colour_max_p;
  ao.temperature.focal_model = a.focal_model;
  ao.classes.degree = a.class_degree;
  ao.classes.min_stars = a.class_min_stars;
  ao.classes.classes = a.classes;
  ao.series_fit.distortion_degree = distortion_degree;
  // One Ceres thread, as in the main calibration: results must not depend on the thread count.
  ao.series_fit.num_threads = 1;
  ao.series_distortion_maps = !a.no_series_maps;
  ao.design_grid_path = a.design_grid;
  std::string why;
  if (!ao.IsValid(&why)) throw OptionsError("analyses: " + why);
  return ao;
}

void AddAnalysisArgsJson(const AnalysisArgs& a, nlohmann::json* j) {
  (*j)["grid"] = a.grid;
  (*j)["target_kf"] = a.target_kf;
  (*j)["min_points"] = a.min_points;
  (*j)["focal_model"] = a.focal_model;
  (*j)["class_degree"] = a.class_degree;
  (*j)["class_min_stars"] = a.class_min_stars;
  (*j)["classes"] = a.classes;
  (*j)["design_grid"] = a.design_grid;
  (*j)["series_maps"] = !a.no_series_maps;
  (*j)["colour_max_p"] = a.colour_max_p;
  (*j)["selection_search_nodes"] = a.selection_search_nodes;
}

void PrintAnalysesSummary(const analysis::AnalysisOutcome& outcome, const std::string& out) {
  std::printf("series analyses (%s/analysis/summary.json):\n", out.c_str());
  for (const auto& [name, block] : outcome.summary["analyses"].items()) {
    const std::string status = block.value("status", std::string("?"));
    std::printf("  %-24s %s%s\n", name.c_str(), status.c_str(),
                status == "ok" ? "" : (": " + block.value("reason", std::string())).c_str());
  }
  const auto& t = outcome.summary["analyses"]["temperature"];
  if (t.contains("model"))
    std::printf("  temperature model on %s: df/dT = %.4f +- %.4f um/C\n",
                t["model"]["sensor"].get<std::string>().c_str(), t["model"]["focal_slope_um_per_c"].get<double>(),
                t["model"]["focal_slope_sigma_um_per_c"].get<double>());
}

}  // namespace starcal::cli
