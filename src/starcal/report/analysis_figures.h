#pragma once
// The figures of the report's Analyses section, chosen per analysis/ file: for each file the
// quantities the paper plots (SPEC section 7), with their units, on axes that mean something.
// Files drawn elsewhere on the page (the paper's fill, intrinsics, temperature figures, the
// arrow maps of the difference files) or that are lists (selections, cells, pairs) get no
// figure here: their table is shown. One registry (AnalysisFigureSpecs) holds every choice.
#include <optional>
#include <string>
#include <vector>

#include "starcal/report/report_figures.h"
#include "starcal/report/report_inputs.h"

namespace starcal::report {

// One trace of an analysis figure: a column drawn against the figure's x.
struct AnalysisTrace {
  std::string column;        // y values
  std::string name;          // legend entry
  std::string error_column;  // 1-sigma error bars ("" = none)
  bool right_axis = false;   // on the right y axis (quantities of another scale)
  bool dashed = false;       // uncorrected / reference values: open markers (hatched bars)
};

// How one analysis file is drawn.
struct AnalysisFigureSpec {
  std::string file;          // analysis/ file name, e.g. "accuracy_frames.csv"
  std::string title, caption;
  std::string x_column;      // "" = the row's index, labelled by label_column
  std::string x_title;
  bool x_is_category = false;
  std::string label_column;  // hover text of each point ("" = none)
  std::string kind;          // "markers", "lines+markers" or "bar"
  std::vector<AnalysisTrace> traces;
  std::string y_title, y2_title;  // with units
};

// Every analysis file that gets a figure, and how.
const std::vector<AnalysisFigureSpec>& AnalysisFigureSpecs();

// The figure of `file` (id "fig-analysis-<name>"); std::nullopt when the registry gives it none,
// the file has fewer than 2 rows, or it lacks the columns (it is then shown as a table only).
std::optional<Figure> AnalysisFigure(const AnalysisFile& file);

}  // namespace starcal::report
