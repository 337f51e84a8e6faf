#pragma once
// The report's figures as Plotly specifications (data + layout JSON) and its HTML blocks
// (notes, tables), built from the inputs of an output folder.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "starcal/report/report.h"
#include "starcal/report/report_inputs.h"

namespace starcal::report {

// One Plotly figure: Plotly.newPlot(id, data, layout).
struct Figure {
  std::string id;       // HTML id of the container (unique)
  std::string title;    // heading above the plot
  std::string caption;  // one line under the heading saying what is drawn
  nlohmann::json data = nlohmann::json::array();
  nlohmann::json layout = nlohmann::json::object();
};

// One item of the page, in order: a figure, or HTML (a note or a table), under a section.
struct ReportBlock {
  std::string section;
  std::optional<Figure> figure;
  std::string html;
};

// All blocks of the page in order. Figures that the data do not allow become notes.
std::vector<ReportBlock> BuildReportBlocks(const ReportInputs& inputs, const ReportOptions& options);

// Blocks of each part (report_figures.cc, report_maps.cc, report_tables.cc).
void AddFillBlocks(const ReportInputs& in, const ReportOptions& o, std::vector<ReportBlock>* out);
void AddIntrinsicsBlocks(const ReportInputs& in, std::vector<ReportBlock>* out);
void AddResidualBlocks(const ReportInputs& in, std::vector<ReportBlock>* out);
void AddAttitudeBlocks(const ReportInputs& in, std::vector<ReportBlock>* out);
void AddVectorFieldBlocks(const ReportInputs& in, const ReportOptions& o, std::vector<ReportBlock>* out);
void AddDistortionBlocks(const ReportInputs& in, const ReportOptions& o, std::vector<ReportBlock>* out);
void AddTemperatureFigure(const ReportInputs& in, const nlohmann::json& stepwise_series, std::vector<ReportBlock>* out);
void AddParameterBlocks(const ReportInputs& in, std::vector<ReportBlock>* out);
void AddAnalysisBlocks(const ReportInputs& in, std::vector<ReportBlock>* out);

// Arrows on the sensor (vector fields): each from base_px along vector_um, hover text per arrow.
struct Arrow {
  Eigen::Vector2d base_px;
  Eigen::Vector2d vector_um;
  std::string text;
};
struct ArrowGroup {
  std::string name, colour;  // legend entry; colour empty: Plotly's default cycle
  std::vector<Arrow> arrows;
};
// An arrow figure over a width_px x height_px sensor, scaled so that a round length near the
// 90th percentile of the arrow lengths spans 0.8 * spacing_px, with a scale arrow at the top
// left; *scale_text says "<L> um drawn as <n> px".
Figure ArrowMap(const std::string& id, const std::vector<ArrowGroup>& groups, int width_px, int height_px,
                double spacing_px, std::string* scale_text);

// A self-contained page (report.html's style and figure drawing) of the blocks, with the
// Plotly.js text inlined; summary_html goes into the header line; *figures = figures drawn.
std::string HtmlPage(const std::string& title, const std::string& summary_html,
                     const std::vector<ReportBlock>& blocks, const std::string& plotly_js, int* figures);
// The text of plotly.min.js (FindPlotlyJs), checked to be inlinable. Throws Error / InputError.
std::string ReadPlotlyJs(const std::string& explicit_path);

// Helpers shared by the parts.
// A number rounded to `digits` significant digits as JSON (null when not finite).
nlohmann::json Rounded(double value, int digits = 6);
// Text with &, <, >, " escaped for HTML.
std::string HtmlEscape(const std::string& text);
// A table row of escaped cells (<th> for a header row).
std::string Row(const std::vector<std::string>& cells, bool header = false);
// An HTML table with a caption, a header row and the rows (cells escaped).
std::string Table(const std::string& caption, const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows);
// A note block ("<p class=note>...").
ReportBlock NoteBlock(const std::string& section, const std::string& text);
// A figure block.
ReportBlock FigureBlock(const std::string& section, Figure figure);
// Plotly axis title object {"title": {"text": text}} merged with extra keys.
nlohmann::json Axis(const std::string& title, nlohmann::json extra = nlohmann::json::object());

}  // namespace starcal::report
