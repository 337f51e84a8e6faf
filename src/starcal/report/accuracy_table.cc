#include "starcal/report/accuracy_table.h"

#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "starcal/report/report_figures.h"

namespace starcal::report {

using nlohmann::json;

std::pair<std::string, std::string> QuantityAndUnit(const std::string& key) {
  if (key == "seconds") return {"solve time", "s"};
  static const std::vector<std::pair<std::string, std::string>> kUnits = {
      {"_um", "um"}, {"_arcsec", "arcsec"}, {"_px", "px"}, {"_mm", "mm"}, {"_deg", "deg"}, {"_c", "C"}, {"_s", "s"}};
  std::string name = key, unit;
  for (const auto& [suffix, u] : kUnits)
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      name.resize(name.size() - suffix.size());
      unit = u;
      break;
    }
  std::string out;
  size_t start = 0;
  while (start <= name.size()) {  // words; "rms" is an acronym
    const size_t end = std::min(name.find('_', start), name.size());
    std::string word = name.substr(start, end - start);
    if (word == "rms") word = "RMS";
    out += (out.empty() ? "" : " ") + word;
    start = end + 1;
  }
  return {out, unit};
}

std::string ValueText(const json& value) {
  if (value.is_number_integer() || value.is_number_unsigned()) return value.dump();
  if (value.is_number()) {
    const double v = value.get<double>();
    return std::isfinite(v) ? fmt::format("{:.4g}", v) : "-";
  }
  if (value.is_string()) return value.get<std::string>();
  if (value.is_boolean()) return value.get<bool>() ? "yes" : "no";
  if (value.is_array() && !value.empty()) {
    std::string out;
    for (const auto& v : value) {
      if (!v.is_number()) return "-";
      out += (out.empty() ? "" : ", ") + ValueText(v);
    }
    return out;
  }
  return "-";
}

std::string AccuracyTablesHtml(const json& accuracy) {
  std::vector<std::vector<std::string>> rows;
  const json* series = nullptr;
  for (const auto& [key, value] : accuracy.items()) {
    if (key == "series" && value.is_array()) {
      series = &value;
      continue;
    }
    auto [name, unit] = QuantityAndUnit(key);
    if (value.is_array() && value.size() == 3) name += " (x, y, z)";
    rows.push_back({name, ValueText(value), unit});
  }
  std::string html = Table("Accuracy against the simulation truth (accuracy.json)", {"quantity", "value", "unit"}, rows);
  if (series == nullptr || series->empty() || !(*series)[0].is_object()) return html;
  std::vector<std::string> keys, header;
  for (const auto& [key, value] : (*series)[0].items()) {
    keys.push_back(key);
    const auto [name, unit] = QuantityAndUnit(key);
    header.push_back(unit.empty() ? name : name + " (" + unit + ")");
  }
  std::vector<std::vector<std::string>> series_rows;
  for (const auto& s : *series) {
    std::vector<std::string> row;
    for (const auto& k : keys) row.push_back(s.is_object() && s.contains(k) ? ValueText(s[k]) : "-");
    series_rows.push_back(row);
  }
  return html + "<div style=\"overflow-x:auto\">" + Table("Per series", header, series_rows) + "</div>";
}

}  // namespace starcal::report
