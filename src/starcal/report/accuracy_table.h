#pragma once
// The accuracy-against-truth table of the report, typed: one row per quantity with its unit
// (from the key's suffix) and 4 significant digits, vectors as (x, y, z), and the per-series
// entries as a table of their own.
#include <string>

#include <nlohmann/json.hpp>

namespace starcal::report {

// Splits a key such as "mapping_error_rms_um" into its quantity ("mapping error RMS") and unit
// ("um"; "" when the key has no unit suffix; "s" for "seconds").
std::pair<std::string, std::string> QuantityAndUnit(const std::string& key);

// A value as text: numbers with 4 significant digits (integers as they are), arrays of numbers
// joined by ", ", strings as they are; "-" for null or anything else.
std::string ValueText(const nlohmann::json& value);

// HTML of accuracy.json: a table of the scalar and vector entries, then one table of the
// `series` entries (a row per series) when there are any.
std::string AccuracyTablesHtml(const nlohmann::json& accuracy);

}  // namespace starcal::report
