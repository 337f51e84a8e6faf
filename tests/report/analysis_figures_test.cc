// The Analyses section's figures are chosen per file: the registry's columns with their units,
// the boresight on its own axis, no figure for files the registry does not draw or for a single
// row, and non-numbers (the "nan" of a reference series) as gaps.
#include <gtest/gtest.h>

#include "starcal/core/csv.h"
#include "starcal/report/analysis_figures.h"

namespace starcal::report {
namespace {

AnalysisFile Csv(const std::string& name, const std::string& text) {
  AnalysisFile f;
  f.name = name;
  f.table = CsvTable::Parse(text, name);
  return f;
}

TEST(AnalysisFigures, AccuracyFramesDrawsTheErrorsPerAxisWithTheBoresightOnTheRightAxis) {
  const auto fig = AnalysisFigure(Csv("accuracy_frames.csv",
      "frame_id,series,exposure_ms,error_x_arcsec,error_y_arcsec,error_z_arcsec,error_uncorrected_x_arcsec,"
      "error_uncorrected_y_arcsec,error_uncorrected_z_arcsec\n"
      "a,s,1000,0.01,0.02,0.3,0.05,0.06,0.4\nb,s,1000,-0.01,0.0,-0.2,nan,0.01,0.5\n"));
  ASSERT_TRUE(fig.has_value());
  EXPECT_EQ(fig->id, "fig-analysis-accuracy_frames");
  ASSERT_EQ(fig->data.size(), 6u);  // X, Y, Z corrected and uncorrected; never exposure_ms
  for (const auto& t : fig->data) EXPECT_NE(t["name"].get<std::string>().find_first_of("XYZ"), std::string::npos);
  EXPECT_EQ(fig->data[2]["yaxis"], "y2");            // Z on the right axis
  EXPECT_FALSE(fig->data[0].contains("yaxis"));
  EXPECT_EQ(fig->data[0]["x"], (nlohmann::json{0, 1}));  // frame index
  EXPECT_EQ(fig->data[0]["y"][1], -0.01);
  EXPECT_TRUE(fig->data[3]["y"][1].is_null());       // "nan" is a gap
  EXPECT_EQ(fig->layout["yaxis"]["title"]["text"], "X, Y error (arcsec)");
  EXPECT_EQ(fig->layout["yaxis2"]["side"], "right");
}

TEST(AnalysisFigures, ErrorBarsComeFromTheSigmaColumn) {
  const auto fig = AnalysisFigure(Csv("repeatability.csv",
      "series,frames,temperature_c,x0_px,y0_px,f_mm,x0_sigma_um,y0_sigma_um,f_sigma_um,dx0_um,dy0_um,df_um\n"
      "s01,18,18.5,2566,1914,125.05,0.6,0.8,0.04,nan,nan,nan\n"
      "s02,18,20.0,2566,1914,125.06,0.7,0.9,0.05,1.5,-0.5,1.8\n"));
  ASSERT_TRUE(fig.has_value());
  ASSERT_EQ(fig->data.size(), 3u);
  EXPECT_EQ(fig->data[0]["x"], (nlohmann::json{"s01", "s02"}));
  EXPECT_EQ(fig->data[0]["error_y"]["array"], (nlohmann::json{0.6, 0.7}));
  EXPECT_EQ(fig->data[2]["y"][1], 1.8);
  EXPECT_TRUE(fig->data[2]["y"][0].is_null());
}

TEST(AnalysisFigures, FilesWithoutASpecOrWithOneRowOrWithoutTheColumnsAreTablesOnly) {
  EXPECT_FALSE(AnalysisFigure(Csv("fill_selection.csv", "series,frames\ns01,18\ns02,18\n")).has_value());
  EXPECT_FALSE(AnalysisFigure(Csv("something_new.csv", "a,b\n1,2\n3,4\n")).has_value());
  EXPECT_FALSE(AnalysisFigure(Csv("accuracy_exposures.csv",
      "exposure_ms,frames,scatter_x_arcsec,scatter_y_arcsec\n1000,72,0.03,0.03\n")).has_value());
  EXPECT_FALSE(AnalysisFigure(Csv("classes.csv", "class,stars\nA,1\nB,2\n")).has_value());
  for (const auto& spec : AnalysisFigureSpecs()) {
    EXPECT_FALSE(spec.y_title.empty()) << spec.file;
    EXPECT_NE(spec.y_title.find('('), std::string::npos) << spec.file << ": the y axis names its unit";
  }
}

}  // namespace
}  // namespace starcal::report
