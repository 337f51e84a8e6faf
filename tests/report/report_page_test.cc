// report.html from a hand-made output folder: figures present with hand-computed values,
// absent data noted, hostile text escaped, missing Plotly a one-line error.
#include "starcal/report/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/report/report_inputs.h"

namespace starcal::report {
namespace {

namespace fs = std::filesystem;

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Output folder: 100 x 50 px sensor, 2 frames, 5 stars (4 used), pinhole camera.
std::string MakeFolder(const std::string& name) {
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/tests/report/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir + "/analysis");
  const camera::SensorGeometry sensor{100, 50, 10.0};
  nlohmann::json cal = camera::ToJson(camera::CameraModel::Pinhole(sensor, 50.0, {0.01, -0.02}));
  cal["fit"] = {{"method", "joint"},
                {"residual_rms_um", 0.5},
                {"series", {{{"series", "s1"}, {"frames", 2}, {"focal_length_mm", 50.0},
                             {"sigma_focal_length_um", 0.2}, {"principal_point_offset_mm", {0.01, -0.02}},
                             {"sigma_principal_point_um", {0.3, 0.4}}}}}};
  cal["uncertainty"] = {{"focal_length_um", 0.2}};
  WriteFileAtomic(dir + "/calibration.json", cal.dump());
  WriteFileAtomic(dir + "/frames.csv",
                  "frame_id,series,time_utc,exposure_ms,stars_detected,stars_identified,stars_used,"
                  "residual_rms_um,sigma_x_arcsec,sigma_y_arcsec,sigma_z_arcsec,temperature_T1_c,status,reason\n"
                  "f</script>1,s1,2016-01-01T00:00:00Z,100,3,3,3,0.5,1.0,1.1,9.0,20.5,ok,\n"
                  "f2,s1,2016-01-01T00:00:04Z,400,2,2,1,0.4,0.8,0.9,7.0,21.0,ok,\n");
  WriteFileAtomic(dir + "/stars.csv",
                  "frame_id,catalog_id,x_px,y_px,x_pred_px,y_pred_px,residual_x_um,residual_y_um,"
                  "residual_uncorrected_x_um,residual_uncorrected_y_um,mag,bv,spectral_class,flux,used\n"
                  "f</script>1,11,0,0,0,0,3,4,6,8,5.0,0.1,A,100,1\n"
                  "f</script>1,12,24.4,24.4,0,0,0,0,0,0,5.5,0.5,F,100,1\n"
                  "f</script>1,13,25,0,0,0,1,1,1,1,6.0,1.5,K,100,1\n"
                  "f2,14,99.9,49.9,0,0,1,1,2,2,6.5,1.5,K,100,1\n"
                  "f2,15,60,30,,,,,,,7.0,1.6,M,100,0\n");
  WriteFileAtomic(dir + "/analysis/temperature_fit.csv", "temperature_c,f_mm\n20,50.001\n21,50.002\n");
  return dir;
}

TEST(ReportPage, MissingPlotlyIsAOneLineError) {
  const std::string dir = MakeFolder("no_plotly");
  ReportOptions o;
  o.plotly_js_path = dir + "/does-not-exist.js";
  try {
    WriteReport(dir, o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("Plotly.js not found at " + o.plotly_js_path), std::string::npos) << msg;
    EXPECT_NE(msg.find("install-js-deps.sh"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(dir + "/report.html"));
}

TEST(ReportPage, MissingCalibrationNamesTheFile) {
  const std::string dir = MakeFolder("no_calibration");
  fs::remove(dir + "/calibration.json");
  ReportOptions o;
  o.plotly_js_path = dir + "/analysis/temperature_fit.csv";  // any file: inputs are read after it
  try {
    WriteReport(dir, o);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), dir + "/calibration.json");
  }
}

// fuzz_report's finding: a frame_id that is not UTF-8 (byte 0xff) went into the figures' hover
// text, and nlohmann's dump threw json::type_error (316) out of WriteReport, not a starcal error.
// Now the page is written with U+FFFD for the bad byte.
TEST(ReportPage, TextThatIsNotUtf8IsReplacedNotThrown) {
  const std::string dir = MakeFolder("not_utf8");
  for (const char* name : {"/frames.csv", "/stars.csv"}) {
    std::string text = ReadFile(dir + name);
    for (size_t p = text.find("f2,"); p != std::string::npos; p = text.find("f2,", p + 4)) text.replace(p, 3, "f\xff" "2,");
    WriteFileAtomic(dir + name, text);
  }
  ReportOptions o;
  o.plotly_js_path = dir + "/analysis/temperature_fit.csv";  // any file without "</script"
  const ReportSummary s = WriteReport(dir, o);
  const std::string page = ReadFile(dir + "/report.html");
  EXPECT_EQ(s.bytes, page.size());
  EXPECT_NE(page.find("f\xef\xbf\xbd" "2"), std::string::npos);  // U+FFFD in UTF-8
}

// Read while writing fuzz_report: a count of frames.csv or a catalog_id of stars.csv outside its
// type's range was cast to int / long long (UBSan: 1e+300 is outside the range of int). Now an
// InputError naming the file and line; an empty count is still 0.
TEST(ReportPage, CountsAndIdsOutOfRangeAreInputErrors) {
  const std::string dir = MakeFolder("out_of_range");
  const std::string frames = ReadFile(dir + "/frames.csv"), stars = ReadFile(dir + "/stars.csv");
  const auto expect_error = [&](const std::string& file, const std::string& from, const std::string& to) {
    WriteFileAtomic(dir + "/frames.csv", frames);
    WriteFileAtomic(dir + "/stars.csv", stars);
    std::string text = ReadFile(dir + "/" + file);
    ASSERT_NE(text.find(from), std::string::npos) << from;
    text.replace(text.find(from), from.size(), to);
    WriteFileAtomic(dir + "/" + file, text);
    try {
      ReadReportInputs(dir);
      ADD_FAILURE() << to;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), dir + "/" + file + ":3") << to;
    }
  };
  expect_error("frames.csv", "400,2,2,1,", "400,2,1e300,1,");   // stars_identified of f2
  expect_error("frames.csv", "400,2,2,1,", "400,2,2,-1,");      // stars_used
  expect_error("frames.csv", "400,2,2,1,", "400,2,2.5,1,");
  expect_error("stars.csv", "f</script>1,12,", "f</script>1,1e30,");  // catalog_id, line 3
  WriteFileAtomic(dir + "/stars.csv", stars);
  std::string text = frames;
  text.replace(text.find("400,2,2,1,"), 10, "400,2,,1,");
  WriteFileAtomic(dir + "/frames.csv", text);
  EXPECT_EQ(ReadReportInputs(dir).frames[1].stars_identified, 0);
}

TEST(ReportPage, FiguresNotesAndEscaping) {
  if (!fs::exists(STARCAL_TEST_PLOTLY_JS)) GTEST_SKIP() << "plotly.min.js not installed (scripts/install-js-deps.sh)";
  const std::string dir = MakeFolder("page");
  ReportOptions o;
  o.plotly_js_path = STARCAL_TEST_PLOTLY_JS;
  o.fill_cells_x = 4;  // 25 x 25 px cells: stars in cells 0, 0, 1, 7, 4 -> 4 of 8 occupied
  o.fill_cells_y = 2;
  const ReportSummary s = WriteReport(dir, o);
  const std::string page = ReadFile(dir + "/report.html");
  EXPECT_EQ(s.bytes, page.size());
  EXPECT_GT(page.size(), ReadFile(STARCAL_TEST_PLOTLY_JS).size());  // inlined
  EXPECT_NE(page.find("K_f = 0.500"), std::string::npos);
  // Per-frame RMS, corrected: frame 1 sqrt((25 + 0 + 2) / 6) = 2.1213; uncorrected sqrt(102 / 6) = 4.1231.
  EXPECT_NE(page.find("2.1213"), std::string::npos);
  EXPECT_NE(page.find("4.1231"), std::string::npos);
  // Figures: fill map, K_f per frame, per series, RMS per frame and per exposure, attitude x2,
  // vector fields x2 (pinhole: no distortion surfaces; joint: no per-frame fits). The analysis
  // CSV is not one the figure registry knows (analysis_figures.h): its table only, no figure.
  EXPECT_EQ(s.figures, 9);
  EXPECT_EQ(Count(page, "class=\"plot\""), 9u);
  EXPECT_EQ(page.find("fig-analysis-"), std::string::npos);
  EXPECT_NE(page.find("pinhole model): no Dx, Dy surfaces"), std::string::npos);
  EXPECT_NE(page.find("x0, y0, f per frame: not available (the joint method"), std::string::npos);
  EXPECT_NE(page.find("No accuracy.json"), std::string::npos);
  EXPECT_NE(page.find("analysis/temperature_fit.csv"), std::string::npos);
  EXPECT_NE(page.find("no analysis/*classes* file"), std::string::npos);
  EXPECT_EQ(page.find("no analysis/*temperature* file"), std::string::npos);
  // The frame id with "</script>" is escaped in the JSON and in the HTML.
  EXPECT_EQ(Count(page, "</script>"), Count(page, "<script>"));
  EXPECT_NE(page.find("f<\\/script>1"), std::string::npos);
}

}  // namespace
}  // namespace starcal::report
