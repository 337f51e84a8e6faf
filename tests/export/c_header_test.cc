// C header export: the header is compiled as C99 by gcc inside the test, run on pixels, and
// its unit vectors compared with CameraModel::DirectionFromPixel (1e-9); also cross-compiled
// for aarch64 (the flight computers) and run under qemu-user when both are installed
// (scripts/install-deps.sh --aarch64); the temperature table against cameras built here from
// the linear temperature law.
#include "starcal/export/c_header_export.h"

#include <gtest/gtest.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "export_test_cameras.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/export/temperature_table.h"

namespace starcal::exports {
namespace {

// The compiler of the driver and the command that runs it (empty: run directly).
struct CTarget {
  std::string compiler = STARCAL_C_COMPILER;
  std::string runner;
};

// Compiles header + a driver that reads "x y T" lines and prints the unit vectors; returns them.
std::vector<Eigen::Vector3d> RunHeader(const std::string& header, const std::string& prefix,
                                       const std::vector<Eigen::Vector3d>& inputs, bool at_temperature,
                                       const std::string& name, const CTarget& target = CTarget()) {
  const std::string dir = ::testing::TempDir() + "/starcal_c_header_" + name;
  MakeDirectories(dir);
  WriteFileAtomic(dir + "/camera.h", header);
  std::string driver = "#include <stdio.h>\n#include \"camera.h\"\nint main(void) {\n"
                       "  double x, y, t, d[3];\n"
                       "  while (scanf(\"%lf %lf %lf\", &x, &y, &t) == 3) {\n";
  driver += at_temperature ? "    " + prefix + "_direction_from_pixel_at(x, y, t, d);\n"
                           : "    " + prefix + "_direction_from_pixel(x, y, d);\n";
  driver += "    printf(\"%.17g %.17g %.17g\\n\", d[0], d[1], d[2]);\n  }\n  return 0;\n}\n";
  WriteFileAtomic(dir + "/driver.c", driver);
  std::ostringstream in;
  in.precision(17);
  for (const auto& v : inputs) in << v.x() << " " << v.y() << " " << v.z() << "\n";
  WriteFileAtomic(dir + "/in.txt", in.str());
  const std::string compile = target.compiler + " -std=c99 -pedantic -Wall -Wextra -Werror -O2 -o " +
                              dir + "/driver " + dir + "/driver.c -lm 2> " + dir + "/compile.log";
  if (std::system(compile.c_str()) != 0) {
    ADD_FAILURE() << "gcc failed: " << ReadFile(dir + "/compile.log");
    return {};
  }
  const std::string run = (target.runner.empty() ? "" : target.runner + " ") + dir + "/driver";
  EXPECT_EQ(std::system((run + " < " + dir + "/in.txt > " + dir + "/out.txt").c_str()), 0);
  std::istringstream out(ReadFile(dir + "/out.txt"));
  std::vector<Eigen::Vector3d> dirs;
  double a, b, c;
  while (out >> a >> b >> c) dirs.emplace_back(a, b, c);
  EXPECT_EQ(dirs.size(), inputs.size());
  return dirs;
}

std::vector<Eigen::Vector3d> PixelsAt(const camera::SensorGeometry& sensor, double temperature_c) {
  std::vector<Eigen::Vector3d> inputs;
  for (const auto& px : camera::PixelGridPx(sensor, 21, 16)) inputs.emplace_back(px.x(), px.y(), temperature_c);
  for (const auto& px : testing::RandomPixels(sensor, 300, 17)) inputs.emplace_back(px.x(), px.y(), temperature_c);
  return inputs;
}

void ExpectMatches(const camera::CameraModel& model, const std::string& name, const CTarget& target = CTarget()) {
  CHeaderOptions options;
  options.prefix = "ogvt";
  const std::string header = CHeader(model, nullptr, options);
  const auto inputs = PixelsAt(model.sensor, 0.0);
  const auto dirs = RunHeader(header, "ogvt", inputs, false, name, target);
  ASSERT_EQ(dirs.size(), inputs.size());
  double worst = 0;
  for (size_t k = 0; k < inputs.size(); ++k)
    worst = std::max(worst, (dirs[k] - model.DirectionFromPixel(inputs[k].head<2>())).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-9) << name;
  std::printf("%s: C header vs DirectionFromPixel max %.2e\n", name.c_str(), worst);
}

TEST(CHeaderExport, CompiledHeaderMatchesTheModel) {
  ExpectMatches(testing::OgvtPolynomial(5, 3, 3.0), "polynomial5");
  ExpectMatches(testing::OgvtBrownConrady(), "brown_conrady");
  ExpectMatches(camera::CameraModel::Pinhole(testing::OgvtSensor(), 125.0, Eigen::Vector2d(0.01, 0.02)), "pinhole");
}

// The same header built by Debian's aarch64 cross compiler and run under qemu-aarch64.
TEST(CHeaderExport, CompiledHeaderMatchesTheModelOnAarch64) {
  const CTarget aarch64{STARCAL_AARCH64_C_COMPILER, STARCAL_AARCH64_EMULATOR};
  if (aarch64.compiler.empty() || aarch64.runner.empty())
    GTEST_SKIP() << "aarch64-linux-gnu-gcc or qemu-aarch64 absent (scripts/install-deps.sh --aarch64)";
  ExpectMatches(testing::OgvtPolynomial(5, 3, 3.0), "polynomial5_aarch64", aarch64);
  ExpectMatches(testing::OgvtBrownConrady(), "brown_conrady_aarch64", aarch64);
}

TEST(CHeaderExport, TemperatureIndexedModelFromCalibrationJson) {
  const camera::CameraModel base = testing::OgvtPolynomial(5, 5, 2.0);
  nlohmann::json calibration = camera::ToJson(base);
  // The block analysis/temperature.h writes: f, u0, v0 polynomials of T - 25 C.
  const double f25 = 124.9, u25 = 0.012, v25 = -0.021;
  calibration["temperature_model"] = {
      {"type", "polynomial"}, {"sensor", "T4"}, {"reference_temperature_c", 25.0}, {"valid_range_c", {15.0, 35.0}},
      {"focal_length_mm", {{"coefficients", {f25, 1.2e-3}}}},
      {"principal_point_u_mm", {{"coefficients", {u25, 2e-4}}}},
      {"principal_point_v_mm", {{"coefficients", {v25, -1e-4}}}}};
  const TemperatureTable table = TemperatureTableFromJson(calibration, base, "cal.json", 5);
  ASSERT_EQ(table.temperatures_c.size(), 5u);
  EXPECT_EQ(table.sensor, "T4");
  EXPECT_DOUBLE_EQ(table.temperatures_c.front(), 15.0);
  EXPECT_DOUBLE_EQ(table.temperatures_c.back(), 35.0);
  CHeaderOptions options;
  options.prefix = "cam";
  const std::string header = CHeader(base, &table, options);
  // Temperatures inside the range (between and at rows) and outside (clamped).
  for (double t : {15.0, 18.3, 25.0, 31.7, 35.0, 40.0, 5.0}) {
    const double tc = std::min(35.0, std::max(15.0, t));
    // Truth: the linear law applied here to the calibration's camera.
    camera::CameraModel truth = base;
    truth.focal_length_mm = f25 + 1.2e-3 * (tc - 25.0);
    truth.principal_point_mm = Eigen::Vector2d(u25 + 2e-4 * (tc - 25.0), v25 - 1e-4 * (tc - 25.0));
    const auto inputs = PixelsAt(base.sensor, t);
    const auto dirs = RunHeader(header, "cam", inputs, true, "temperature" + std::to_string(static_cast<int>(t * 10)));
    ASSERT_EQ(dirs.size(), inputs.size());
    double worst = 0, moved = 0;
    for (size_t k = 0; k < inputs.size(); ++k) {
      const Eigen::Vector3d expected = truth.DirectionFromPixel(inputs[k].head<2>());
      worst = std::max(worst, (dirs[k] - expected).cwiseAbs().maxCoeff());
      moved = std::max(moved, (expected - base.DirectionFromPixel(inputs[k].head<2>())).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9) << t;
    EXPECT_GT(moved, 1e-6) << "temperature law has no effect at " << t;
  }
}

TEST(CHeaderExport, BadInputs) {
  CHeaderOptions options;
  options.prefix = "9cam";
  EXPECT_THROW(CHeader(testing::OgvtBrownConrady(), nullptr, options), OptionsError);
  nlohmann::json calibration = camera::ToJson(testing::OgvtBrownConrady());
  calibration["temperature_model"] = {{"type", "spline"}, {"sensor", "T4"}};
  try {
    TemperatureTableFromJson(calibration, testing::OgvtBrownConrady(), "cal.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_EQ(std::string(e.what()).rfind("cal.json: ", 0), 0u);
  }
  calibration["temperature_model"] = {{"type", "polynomial"}, {"sensor", "T4"}, {"reference_temperature_c", 20}};
  EXPECT_THROW(TemperatureTableFromJson(calibration, testing::OgvtBrownConrady(), "cal.json"), InputError);
  calibration["temperature_model"] = {{"type", "none"}};
  EXPECT_TRUE(TemperatureTableFromJson(calibration, testing::OgvtBrownConrady(), "cal.json").empty());
}

// Sensor names that would break the header (a quote or backslash in its string literal, "*/"
// closing its comment early, a "??/" trigraph, a newline): refused with the file named, and by
// CHeader itself; an ordinary name with spaces and punctuation is written as it is.
TEST(CHeaderExport, SensorNamesThatBreakTheHeaderAreRefused) {
  const camera::CameraModel base = testing::OgvtBrownConrady();
  nlohmann::json calibration = camera::ToJson(base);
  calibration["temperature_model"] = {
      {"type", "polynomial"}, {"sensor", ""}, {"reference_temperature_c", 25.0}, {"valid_range_c", {15.0, 35.0}},
      {"focal_length_mm", {{"coefficients", {base.focal_length_mm, 1.2e-3}}}},
      {"principal_point_u_mm", {{"coefficients", {0.0}}}},
      {"principal_point_v_mm", {{"coefficients", {0.0}}}}};
  for (const std::string bad : {"T\"4", "T\\4", "T*/ int x; /*", "T??/", "T\n4", "T\xc3\xa9" "4"}) {
    calibration["temperature_model"]["sensor"] = bad;
    try {
      TemperatureTableFromJson(calibration, base, "cal.json");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), "cal.json");
      EXPECT_NE(std::string(e.what()).find("'temperature_model.sensor'"), std::string::npos);
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
  calibration["temperature_model"]["sensor"] = "T4 (board-1, +Z)";
  TemperatureTable table = TemperatureTableFromJson(calibration, base, "cal.json", 3);
  EXPECT_NE(CHeader(base, &table, CHeaderOptions()).find("_temperature_sensor[] = \"T4 (board-1, +Z)\";"),
            std::string::npos);
  table.sensor = "T*/4";
  EXPECT_THROW(CHeader(base, &table, CHeaderOptions()), OptionsError);
}

// A flipped readout parity: the header says so (PARITY_FLIPPED 1, column_sign -1) and, compiled
// and run, maps pixels as the flipped model does.
TEST(CHeaderExport, FlippedParityIsCarriedAndTheCompiledHeaderMatchesTheModel) {
  camera::CameraModel flipped = testing::OgvtPolynomial(5, 3, 3.0);
  flipped.sensor.parity = Parity::kFlipped;
  CHeaderOptions options;
  options.prefix = "ogvt";
  const std::string header = CHeader(flipped, nullptr, options);
  EXPECT_NE(header.find("#define OGVT_PARITY_FLIPPED 1"), std::string::npos);
  EXPECT_NE(CHeader(testing::OgvtBrownConrady(), nullptr, options).find("#define OGVT_PARITY_FLIPPED 0"),
            std::string::npos);
  ExpectMatches(flipped, "polynomial5_flipped");
  camera::CameraModel bc = testing::OgvtBrownConrady();
  bc.sensor.parity = Parity::kFlipped;
  ExpectMatches(bc, "brown_conrady_flipped");
}

}  // namespace
}  // namespace starcal::exports
