// The typed accuracy table: quantity names and units from the keys, 4 significant digits,
// vectors as (x, y, z), per-series entries as their own table.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "starcal/report/accuracy_table.h"

namespace starcal::report {
namespace {

TEST(AccuracyTable, KeysBecomeQuantitiesWithUnits) {
  EXPECT_EQ(QuantityAndUnit("mapping_error_rms_um"), std::make_pair(std::string("mapping error RMS"), std::string("um")));
  EXPECT_EQ(QuantityAndUnit("attitude_sigma_rms_arcsec").second, "arcsec");
  EXPECT_EQ(QuantityAndUnit("frames"), std::make_pair(std::string("frames"), std::string("")));
  EXPECT_EQ(QuantityAndUnit("seconds"), std::make_pair(std::string("solve time"), std::string("s")));
}

TEST(AccuracyTable, ValuesHaveFourSignificantDigits) {
  EXPECT_EQ(ValueText(0.088412345678901234), "0.08841");
  EXPECT_EQ(ValueText(nlohmann::json::array({1.23456, 2.0, 3e-7})), "1.235, 2, 3e-07");
  EXPECT_EQ(ValueText(24), "24");
  EXPECT_EQ(ValueText("joint"), "joint");
  EXPECT_EQ(ValueText(nullptr), "-");
}

TEST(AccuracyTable, SeriesGoToTheirOwnTable) {
  const nlohmann::json acc = {{"mapping_error_rms_um", 0.0884123456789},
                              {"attitude_error_rms_arcsec", {0.1, 0.2, 0.3}},
                              {"series", {{{"series", "s01"}, {"x0_error_um", 0.0123456}}}}};
  const std::string html = AccuracyTablesHtml(acc);
  EXPECT_NE(html.find("<td>mapping error RMS</td><td>0.08841</td><td>um</td>"), std::string::npos) << html;
  EXPECT_NE(html.find("<td>attitude error RMS (x, y, z)</td><td>0.1, 0.2, 0.3</td><td>arcsec</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>x0 error (um)</th>"), std::string::npos);
  EXPECT_NE(html.find("<td>s01</td><td>0.01235</td>"), std::string::npos);
  EXPECT_EQ(html.find("0.0884123456789"), std::string::npos);  // no raw 17-digit numbers
}

}  // namespace
}  // namespace starcal::report
