#include "starcal/report/report.h"

#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/report/report_figures.h"
#include "starcal/report/report_inputs.h"

#ifndef STARCAL_DEFAULT_PLOTLY_JS
#define STARCAL_DEFAULT_PLOTLY_JS ""
#endif

namespace starcal::report {

using nlohmann::json;

bool ReportOptions::IsValid(std::string* error) const {
  if (fill_cells_x < 1 || fill_cells_y < 1 || vector_cells_x < 1 || vector_cells_y < 1) {
    *error = "cell counts must be at least 1";
    return false;
  }
  if (distortion_cols < 2 || distortion_rows < 2) {
    *error = "the distortion grid needs at least 2 x 2 points";
    return false;
  }
  if (max_star_points < 1) {
    *error = "max_star_points must be at least 1";
    return false;
  }
  return true;
}

std::string FindPlotlyJs(const std::string& explicit_path) {
  std::string path = explicit_path, from = "--plotly-js";
  if (path.empty()) {
    const char* env = std::getenv("STARCAL_PLOTLY_JS");
    if (env && *env) path = env, from = "STARCAL_PLOTLY_JS";
  }
  if (path.empty()) path = STARCAL_DEFAULT_PLOTLY_JS, from = "the built-in path";
  std::error_code ec;
  if (path.empty() || !std::filesystem::is_regular_file(path, ec))
    throw Error("Plotly.js not found at " + (path.empty() ? std::string("(none)") : path) + " (" + from +
                "): run scripts/install-js-deps.sh or pass --plotly-js / set STARCAL_PLOTLY_JS to plotly.min.js");
  return path;
}

namespace {

// JSON text safe inside a <script> element ("</" cannot close it). Text from the run folder's
// CSVs that is not UTF-8 is written with U+FFFD in place of its bad bytes (dump would throw).
std::string ScriptJson(const json& j) {
  std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '<' && i + 1 < s.size() && s[i + 1] == '/') out += "<\\";
    else out += s[i];
  }
  return out;
}

const char* kStyle = R"(body{font-family:system-ui,sans-serif;margin:0 auto;max-width:1200px;padding:0 16px;color:#222}
h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;margin-top:2em}h3{font-size:1.05em;margin-bottom:0}
.caption{color:#555;font-size:.9em;margin:.2em 0}.note{color:#8a5a00;font-size:.9em}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}td,th{border:1px solid #ddd;padding:2px 8px;text-align:left}
caption{text-align:left;font-weight:600;padding:4px 0}#report-status{font-size:.8em;color:#555}
.plot{min-height:300px}nav a{margin-right:1em})";

// Records errors before Plotly loads, so that a failing library shows in the status.
const char* kErrorCapture = R"(window.starcalErrors=[];
window.addEventListener('error',function(e){window.starcalErrors.push(String(e.message||e));});
(function(){var ce=console.error;console.error=function(){window.starcalErrors.push(Array.prototype.join.call(arguments,' '));ce.apply(console,arguments);};})();)";

// Draws every figure and writes the outcome into #report-status (data-state ok | error).
const char* kDraw = R"((function(){
var status=document.getElementById('report-status');
function done(text,state){status.textContent=text;status.setAttribute('data-state',state);}
if(typeof Plotly==='undefined'){done('error: Plotly.js did not load','error');return;}
// report.html?only=fig-a,fig-b shows just those figures (for screenshots and links).
var only=new URLSearchParams(location.search).get('only');
if(only){var keep=only.split(',');
  FIGURES=FIGURES.filter(function(f){return keep.indexOf(f.id)>=0;});
  Array.prototype.forEach.call(document.body.children,function(e){
    if(!e.classList.contains('header')&&keep.indexOf(e.getAttribute('data-figure'))<0&&e.tagName!=='SCRIPT')e.style.display='none';});}
Promise.all(FIGURES.map(function(f){return Plotly.newPlot(f.id,f.data,f.layout,{responsive:true,displaylogo:false});}))
.then(function(){
  var empty=FIGURES.filter(function(f){var gd=document.getElementById(f.id);
    return !gd.querySelector('.main-svg')||!gd.data||gd.data.length===0;}).map(function(f){return 'empty '+f.id;});
  var problems=window.starcalErrors.concat(empty);
  if(problems.length)done('error: '+problems.join('; '),'error');
  else done('ok: '+FIGURES.length+' figures rendered','ok');
}).catch(function(e){done('error: '+e,'error');});
})();)";

}  // namespace

std::string HtmlPage(const std::string& title, const std::string& summary_html,
                     const std::vector<ReportBlock>& blocks, const std::string& plotly_js, int* figures) {
  std::string body, nav;
  std::string section;
  json specs = json::array();
  for (const auto& b : blocks) {
    if (b.section != section) {
      section = b.section;
      const std::string anchor = "sec-" + std::to_string(specs.size()) + "-" + std::to_string(body.size());
      body += "<h2 id=\"" + anchor + "\">" + HtmlEscape(section) + "</h2>\n";
      nav += "<a href=\"#" + anchor + "\">" + HtmlEscape(section) + "</a>";
    }
    if (b.figure) {
      const Figure& f = *b.figure;
      body += "<div class=\"figure\" data-figure=\"" + f.id + "\"><h3>" + HtmlEscape(f.title) + "</h3><p class=\"caption\">" +
              HtmlEscape(f.caption) + "</p>\n<div id=\"" + f.id + "\" class=\"plot\"></div></div>\n";
      json layout = f.layout;
      // A right-hand axis needs room for its tick labels and title (they were clipped at r = 20).
      layout["margin"] = {{"t", 20}, {"r", layout.contains("yaxis2") ? 80 : 20}};
      specs.push_back({{"id", f.id}, {"data", f.data}, {"layout", layout}});
    } else {
      body += b.html + "\n";
    }
  }
  *figures = static_cast<int>(specs.size());
  std::string page;
  page.reserve(plotly_js.size() + body.size() + 1024 * 1024);
  page += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + HtmlEscape(title) + "</title>\n<style>";
  page += kStyle;
  page += "</style>\n<script>";
  page += kErrorCapture;
  page += "</script>\n<script>\n";
  page += plotly_js;
  page += "\n</script>\n</head><body>\n<h1 class=\"header\">" + HtmlEscape(title) + "</h1>\n";
  page += fmt::format("<p class=\"header\">{} <span id=\"report-status\" data-state=\"pending\">"
                      "rendering...</span></p>\n<nav>{}</nav>\n",
                      summary_html, nav);
  page += body;
  page += "<script>\nvar FIGURES=" + ScriptJson(specs) + ";\n" + kDraw + "\n</script>\n</body></html>\n";
  return page;
}

std::string ReadPlotlyJs(const std::string& explicit_path) {
  const std::string plotly_path = FindPlotlyJs(explicit_path);
  const std::string plotly_js = ReadFile(plotly_path);
  if (plotly_js.find("</script") != std::string::npos)
    throw InputError(plotly_path, "contains '</script' and cannot be inlined");
  return plotly_js;
}

namespace {

std::string BuildPage(const ReportInputs& in, const std::vector<ReportBlock>& blocks, const std::string& plotly_js,
                      int* figures) {
  const json& prov = in.calibration.value("provenance", json::object());
  return HtmlPage("starcal calibration report: " + in.dir,
                  fmt::format("starcal {}; {} frames, {} identified stars.",
                              prov.value("starcal_version", std::string(STARCAL_VERSION)), in.frames.size(),
                              in.stars.size()),
                  blocks, plotly_js, figures);
}

}  // namespace

ReportSummary WriteReport(const std::string& dir, const ReportOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw OptionsError("report options: " + error);
  const std::string plotly_js = ReadPlotlyJs(options.plotly_js_path);
  const ReportInputs inputs = ReadReportInputs(dir);
  const std::vector<ReportBlock> blocks = BuildReportBlocks(inputs, options);
  ReportSummary summary;
  summary.path = dir + "/report.html";
  for (const auto& b : blocks)
    if (!b.figure && b.html.rfind("<p class=\"note\">", 0) == 0) summary.notes.push_back(b.html.substr(16, b.html.size() - 20));
  const std::string page = BuildPage(inputs, blocks, plotly_js, &summary.figures);
  WriteFileAtomic(summary.path, page);
  summary.bytes = page.size();
  return summary;
}

}  // namespace starcal::report
