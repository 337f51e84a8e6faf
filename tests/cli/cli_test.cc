// The starcal program, run as a user would: exit codes, one-line errors naming the file and
// the problem, no partial outputs, and a small simulate -> calibrate run checked against truth.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code;
  std::string out, err;
};

Outcome RunStarcal(const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("starcal_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = std::string(STARCAL_PROGRAM) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("starcal_cli_case_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
  // A valid manifest with one frame whose detections file is `det`.
  std::string Manifest(const std::string& frames_json, const std::string& extra = "") {
    return Write("m.json", R"({"camera": {"width_px": 1024, "height_px": 768, "pixel_pitch_um": 6.9,
      "focal_length_mm": 35.0}, )" + extra + R"("frames": )" + frames_json + "}");
  }
  static int Lines(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
  }
  // The run failed with a one-line message containing `what`, and wrote no output folder.
  void ExpectCleanFailure(const Outcome& o, const std::string& what, const fs::path& out) {
    EXPECT_NE(o.exit_code, 0);
    EXPECT_EQ(Lines(o.err), 1) << o.err;
    EXPECT_NE(o.err.find(what), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(out / "calibration.json"));
    EXPECT_FALSE(fs::exists(out / "frames.csv"));
  }
  fs::path dir_;
};

TEST_F(Cli, WrongOptionsExitWithCodeTwo) {
  auto o = RunStarcal("calibrate");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_EQ(Lines(o.err), 1) << o.err;
  o = RunStarcal("simulate --frames -3 --out x");
  EXPECT_EQ(o.exit_code, 2);
  o = RunStarcal("nonsense");
  EXPECT_EQ(o.exit_code, 2);
  o = RunStarcal("calibrate m.json --out x --method magic");
  EXPECT_EQ(o.exit_code, 2);
  o = RunStarcal("--help");
  EXPECT_EQ(o.exit_code, 0);
  for (const char* sub : {"simulate", "identify", "calibrate", "run", "attitude", "map"}) {
    o = RunStarcal(std::string(sub) + " --help");
    EXPECT_EQ(o.exit_code, 0) << sub;
    EXPECT_NE(o.out.find("--out"), std::string::npos) << sub;
  }
}

TEST_F(Cli, MalformedManifestsNameTheFileAndTheKey) {
  const fs::path out = dir_ / "out";
  const std::string det = Write("d.csv", "x_px,y_px,flux\n1,2,3\n");
  // Not JSON.
  std::string m = Write("bad.json", "{ not json");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "bad.json", out);
  // Missing key.
  m = Write("m1.json", R"({"camera": {"width_px": 1024, "height_px": 768, "focal_length_mm": 35},
                          "frames": [{"id": "a", "time_utc": "2020-01-01T00:00:00Z", "detections": "d.csv"}]})");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "camera.pixel_pitch_um: missing", out);
  // Wrong type.
  m = Manifest(R"([{"id": "a", "time_utc": 5, "detections": "d.csv"}])");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "frames[0].time_utc", out);
  // Bad time.
  m = Manifest(R"([{"id": "a", "time_utc": "2020-13-45T00:00:00Z", "detections": "d.csv"}])");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "frames[0].time_utc", out);
  // Unknown catalogue format.
  m = Manifest(R"([{"id": "a", "time_utc": "2020-01-01T00:00:00Z", "detections": "d.csv"}])",
               R"("catalog": {"format": "tycho9"}, )");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "unknown catalogue format", out);
  // Missing detections file.
  m = Manifest(R"([{"id": "a", "time_utc": "2020-01-01T00:00:00Z", "detections": "nope.csv"}])");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "nope.csv", out);
  // Missing manifest.
  ExpectCleanFailure(RunStarcal("calibrate " + (dir_ / "absent.json").string() + " --out " + out.string()),
                     "absent.json", out);
  (void)det;
}

// A minimal FITS image (BITPIX 8) of width x height px, all zero, written by hand.
std::string TinyFits(int width, int height) {
  std::string header;
  auto card = [&](const std::string& text) { header += text + std::string(80 - text.size(), ' '); };
  card("SIMPLE  =                    T");
  card("BITPIX  =                    8");
  card("NAXIS   =                    2");
  char line[81];
  std::snprintf(line, sizeof line, "NAXIS1  = %20d", width);
  card(line);
  std::snprintf(line, sizeof line, "NAXIS2  = %20d", height);
  card(line);
  card("END");
  header.resize(2880, ' ');
  std::string data(static_cast<size_t>(width) * height, '\0');
  data.resize((data.size() + 2879) / 2880 * 2880, '\0');
  return header + data;
}

// camera.bad_pixel_mask of another size than the sensor: exit 1 and one line naming the mask
// file and both sizes, before any work, for detect and calibrate alike.
TEST_F(Cli, BadPixelMaskOfTheWrongSizeIsAOneLineError) {
  const fs::path out = dir_ / "out";
  Write("d.csv", "x_px,y_px,flux\n1,2,3\n");
  const std::string mask = Write("mask.fits", TinyFits(10, 12));
  const std::string m = Write("m.json", R"({"camera": {"width_px": 1024, "height_px": 768, "pixel_pitch_um": 6.9,
      "focal_length_mm": 35.0, "bad_pixel_mask": "mask.fits"},
      "frames": [{"id": "a", "time_utc": "2020-01-01T00:00:00Z", "detections": "d.csv"}]})");
  for (const char* command : {"detect", "calibrate"}) {
    const Outcome o = RunStarcal(std::string(command) + " " + m + " --out " + out.string());
    EXPECT_EQ(o.exit_code, 1) << command << ": " << o.err;
    EXPECT_EQ(Lines(o.err), 1) << o.err;
    EXPECT_NE(o.err.find(mask), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("bad-pixel mask is 10 x 12 px, the camera 1024 x 768"), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(out / "detect.json"));
    EXPECT_FALSE(fs::exists(out / "calibration.json"));
  }
  // The right size is read (all zero: nothing masked) and detect passes the frame through.
  std::ofstream(mask, std::ios::binary) << TinyFits(1024, 768);
  const Outcome o = RunStarcal("detect " + m + " --out " + out.string() + " --quiet");
  EXPECT_EQ(o.exit_code, 0) << o.err;
}

// --fixed-pattern median on fewer than 5 image frames: exit 1, one line naming the manifest and
// the count, nothing written; a wrong camera.dark_frame size: one line naming key and file.
TEST_F(Cli, FixedPatternMedianNeedsFiveFramesAndTheDarkFrameTheSensorSize) {
  const fs::path out = dir_ / "out";
  Write("a.fits", TinyFits(64, 48));
  Write("b.fits", TinyFits(64, 48));
  Write("c.fits", TinyFits(64, 48));
  const std::string dark = Write("dark.fits", TinyFits(10, 12));
  const std::string frames = R"("frames": [{"id": "a", "time_utc": "2020-01-01T00:00:00Z", "image": "a.fits"},
      {"id": "b", "time_utc": "2020-01-01T00:00:00Z", "image": "b.fits"},
      {"id": "c", "time_utc": "2020-01-01T00:00:00Z", "image": "c.fits"}]})";
  const std::string camera = R"({"camera": {"width_px": 64, "height_px": 48, "pixel_pitch_um": 6.9, "channel": "red")";
  const std::string m = Write("m.json", camera + "}, " + frames);
  Outcome o = RunStarcal("detect " + m + " --out " + out.string() + " --fixed-pattern median");
  EXPECT_EQ(o.exit_code, 1) << o.err;
  EXPECT_EQ(Lines(o.err), 1) << o.err;
  EXPECT_NE(o.err.find("m.json"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("needs at least 5 image frames, the series has 3"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(out / "detect.json"));
  o = RunStarcal("detect " + m + " --out " + out.string() + " --fixed-pattern mean");
  EXPECT_EQ(o.exit_code, 2) << o.err;
  const std::string with_dark = Write("d.json", camera + R"(, "dark_frame": "dark.fits"}, )" + frames);
  o = RunStarcal("detect " + with_dark + " --out " + out.string());
  EXPECT_EQ(o.exit_code, 1) << o.err;
  EXPECT_EQ(Lines(o.err), 1) << o.err;
  EXPECT_NE(o.err.find("camera.dark_frame: '" + dark + "': dark frame is 10 x 12 px, the camera 64 x 48"),
            std::string::npos) << o.err;
}

TEST_F(Cli, CorruptCatalogueIsAnError) {
  const fs::path out = dir_ / "out";
  Write("d.csv", "x_px,y_px,flux\n1,2,3\n");
  const std::string cat = Write("hip_main.dat", "garbage|line|\nmore|garbage\n");
  const std::string m = Manifest(R"([{"id": "a", "time_utc": "2020-01-01T00:00:00Z", "detections": "d.csv",
      "pointing_hint": {"ra_deg": 10, "dec_deg": 20}}])",
                                 R"("catalog": {"path": ")" + cat + R"(", "format": "hip_main"}, )");
  ExpectCleanFailure(RunStarcal("calibrate " + m + " --out " + out.string()), "hip_main.dat", out);
}

TEST_F(Cli, MalformedDetectionsAndTooFewStarsAreReportedPerFrame) {
  const fs::path out = dir_ / "out";
  Write("bad.csv", "x_px,y_px,flux\n1,2,3\n4,abc,6\n");
  Write("few.csv", "x_px,y_px,flux\n1,2,3\n4,5,6\n");
  const std::string m = Manifest(R"([
      {"id": "a", "time_utc": "2020-01-01T00:00:00Z", "detections": "bad.csv", "pointing_hint": {"ra_deg": 10, "dec_deg": 20}},
      {"id": "b", "time_utc": "2020-01-01T00:00:00Z", "detections": "few.csv", "pointing_hint": {"ra_deg": 10, "dec_deg": 20}}])");
  const auto o = RunStarcal("calibrate " + m + " --out " + out.string());
  EXPECT_NE(o.exit_code, 0);
  // Each frame is reported with its reason; the malformed row is named with file and line.
  EXPECT_NE(o.err.find("skipped frame a"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("bad.csv:3"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("skipped frame b"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(out / "calibration.json"));
}

TEST_F(Cli, SimulateCalibrateAndMapAgreeWithTruth) {
  const fs::path sim = dir_ / "sim", cal = dir_ / "cal";
  auto o = RunStarcal("simulate --preset tetra3 --frames 12 --step-deg 30 --stars 60 --sigma-um 0.5 --out " + sim.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  o = RunStarcal("calibrate " + (sim / "manifest.json").string() + " --out " + cal.string() +
          " --distortion-degree 3 --quiet --truth " + (sim / "truth.json").string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  for (const char* f : {"calibration.json", "frames.csv", "stars.csv", "accuracy.json"})
    EXPECT_TRUE(fs::exists(cal / f)) << f;
  std::ifstream acc_file(cal / "accuracy.json");
  const auto acc = nlohmann::json::parse(acc_file);
  // 12 frames x 60 stars at 0.5 um: mapping error well below the noise per star.
  EXPECT_LT(acc.at("mapping_error_rms_um").get<double>(), 0.15);
  EXPECT_NEAR(acc.at("residual_rms_um").get<double>() / acc.at("expected_rms_um").get<double>(), 1.0, 0.1);
  std::ifstream cal_file(cal / "calibration.json");
  const auto cj = nlohmann::json::parse(cal_file);
  for (const char* key : {"model", "image_size_px", "pixel_pitch_um", "focal_length_mm", "principal_point_px",
                          "principal_point_offset_mm", "distortion", "temperature_model", "uncertainty",
                          "covariance", "fit", "valid_for", "provenance"})
    EXPECT_TRUE(cj.contains(key)) << key;
  // map: pixel -> direction -> pixel round trip through the program.
  const std::string px = Write("px.csv", "x_px,y_px\n0,0\n511.5,383.5\n1023,767\n");
  o = RunStarcal("map --calibration " + (cal / "calibration.json").string() + " --pixels " + px + " --out " +
          (dir_ / "dirs.csv").string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  o = RunStarcal("map --calibration " + (cal / "calibration.json").string() + " --directions " + (dir_ / "dirs.csv").string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  std::istringstream lines(o.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "X,Y,Z,x_px,y_px");
  std::getline(lines, line);
  const double x = std::stod(line.substr(line.rfind(',', line.rfind(',') - 1) + 1));
  EXPECT_NEAR(x, 0.0, 1e-6);

  // identify: one line per frame; frames.csv ends with the identification columns; stars.csv
  // predicts every identified star (nominal camera with the identified f: within a few px of
  // the measured centre, the simulation's distortion included).
  const fs::path id = dir_ / "id";
  o = RunStarcal("identify " + (sim / "manifest.json").string() + " --out " + id.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.out.find("by hint, "), std::string::npos) << o.out;
  std::ifstream frames_csv(id / "frames.csv");
  std::getline(frames_csv, line);
  const std::string tail = "status,reason,identified_by,identified_focal_length_mm,parity,false_match_probability,"
                           "identification_ms,hint_note";
  EXPECT_EQ(line.substr(line.size() - tail.size()), tail) << line;
  auto fields = [](const std::string& row) {
    std::vector<std::string> v;
    std::stringstream ss(row);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(cell);
    return v;
  };
  std::ifstream stars_csv(id / "stars.csv");
  std::getline(stars_csv, line);
  ASSERT_EQ(line.rfind("frame_id,catalog_id,x_px,y_px,x_pred_px,y_pred_px,", 0), 0u) << line;
  int rows = 0;
  double worst_px = 0;
  while (std::getline(stars_csv, line)) {
    const auto v = fields(line);
    ASSERT_GE(v.size(), 6u) << line;
    ASSERT_FALSE(v[4].empty() || v[5].empty()) << line;
    worst_px = std::max(worst_px, std::hypot(std::stod(v[2]) - std::stod(v[4]), std::stod(v[3]) - std::stod(v[5])));
    ++rows;
  }
  EXPECT_GT(rows, 12 * 30);
  EXPECT_LT(worst_px, 3.0);  // the guided match's final tolerance
}

TEST_F(Cli, MapAppliesTheCalibrationsPixelPhaseBothWays) {
  // A pinhole camera (principal point at the sensor centre) with a pixel-phase block.
  const std::string camera = R"("model": {"name": "smetanin2017-generalized-distortion", "version": 1},
      "image_size_px": [1024, 768], "pixel_pitch_um": 6.9, "focal_length_mm": 35.0,
      "principal_point_offset_mm": [0, 0], "distortion": {"type": "none"})";
  const std::string cal = Write("cal.json", "{" + camera + R"(, "pixel_phase": {"x_sin_px": [0.05], "y_sin_px": [-0.03]}})");
  const std::string px = Write("px.csv", "x_px,y_px\n10.25,20.8\n");
  auto o = RunStarcal("map --calibration " + cal + " --pixels " + px + " --pixel-phase --out " + (dir_ / "d.csv").string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  std::ifstream in(dir_ / "d.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  std::vector<double> v;
  std::istringstream cells(row);
  for (std::string c; std::getline(cells, c, ',');) v.push_back(std::stod(c));
  ASSERT_EQ(v.size(), 5u) << row;
  // x + 0.05 sin(2 pi 0.25), y - 0.03 sin(2 pi (-0.2)), then the pinhole: X/Z = (x - 511.5) pitch / f.
  const double x = 10.25 + 0.05, y = 20.8 - 0.03 * std::sin(2 * M_PI * -0.2);
  EXPECT_NEAR(v[2] / v[4], (x - 511.5) * 6.9e-3 / 35.0, 1e-12);
  EXPECT_NEAR(v[3] / v[4], (y - 383.5) * 6.9e-3 / 35.0, 1e-12);
  // Back: the directions give the measured centroids again.
  o = RunStarcal("map --calibration " + cal + " --directions " + (dir_ / "d.csv").string() + " --pixel-phase");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const std::string back = o.out.substr(o.out.find('\n') + 1);
  std::vector<double> w;
  std::istringstream back_cells(back);
  for (std::string c; std::getline(back_cells, c, ',');) w.push_back(std::stod(c));
  ASSERT_EQ(w.size(), 5u) << o.out;
  EXPECT_NEAR(w[3], 10.25, 1e-9);
  EXPECT_NEAR(w[4], 20.8, 1e-9);
  // A calibration without the block: a clean error naming it.
  const std::string plain = Write("plain.json", "{" + camera + "}");
  o = RunStarcal("map --calibration " + plain + " --pixels " + px + " --pixel-phase");
  EXPECT_NE(o.exit_code, 0);
  EXPECT_NE(o.err.find("plain.json"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("pixel_phase"), std::string::npos) << o.err;
}

TEST_F(Cli, MapRefusesWhatTheCalibrationCannotApply) {
  const std::string camera = R"("model": {"name": "smetanin2017-generalized-distortion", "version": 1},
      "image_size_px": [1024, 768], "pixel_pitch_um": 6.9, "focal_length_mm": 35.0,
      "principal_point_offset_mm": [0, 0], "distortion": {"type": "none"})";
  const std::string plain = Write("plain.json", "{" + camera + "}");
  const std::string px = Write("px.csv", "x_px,y_px\n10,20\n");
  const fs::path out = dir_ / "out.csv";
  auto refused = [&](const std::string& args, const std::string& what, int exit_code = 1) {
    const Outcome o = RunStarcal(args);
    EXPECT_EQ(o.exit_code, exit_code) << args << "\n" << o.err;
    EXPECT_EQ(Lines(o.err), 1) << o.err;
    EXPECT_NE(o.err.find(what), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  };
  // A temperature or a class the calibration has no model for: an error, not the reference camera.
  refused("map --calibration " + plain + " --pixels " + px + " --temperature-c 25 --out " + out.string(),
          "plain.json: has no temperature model");
  refused("map --calibration " + plain + " --pixels " + px + " --spectral-class M --out " + out.string(),
          "plain.json: has no colour term");
  // Pixels and directions outside the model's domain: named by file and line.
  const std::string wild = Write("wild.csv", "x_px,y_px\n10,20\n1e308,5\n");
  refused("map --calibration " + plain + " --pixels " + wild + " --out " + out.string(), "wild.csv:3: pixel");
  const std::string behind = Write("behind.csv", "X,Y,Z\n0,0,1\n0.1,0,-1\n");
  refused("map --calibration " + plain + " --directions " + behind + " --out " + out.string(), "behind.csv:3");
  // A temperature model: applied in range, clamped with a warning outside it.
  const std::string warm = Write("warm.json", "{" + camera + R"(, "temperature_model": {"type": "polynomial",
      "sensor": "T4", "reference_temperature_c": 20, "valid_range_c": [15, 25],
      "focal_length_mm": {"coefficients": [35.0, 0.001]}, "principal_point_u_mm": {"coefficients": [0]},
      "principal_point_v_mm": {"coefficients": [0]}}})");
  const std::string edge = Write("edge.csv", "x_px,y_px\n1000,700\n");
  Outcome at25 = RunStarcal("map --calibration " + warm + " --pixels " + edge + " --temperature-c 25");
  Outcome at40 = RunStarcal("map --calibration " + warm + " --pixels " + edge + " --temperature-c 40");
  ASSERT_EQ(at25.exit_code, 0) << at25.err;
  ASSERT_EQ(at40.exit_code, 0) << at40.err;
  EXPECT_EQ(at25.out, at40.out);
  EXPECT_TRUE(at25.err.empty()) << at25.err;
  EXPECT_NE(at40.err.find("outside the temperature model's valid range [15, 25] C"), std::string::npos) << at40.err;
  refused("map --calibration " + warm + " --pixels " + edge + " --temperature-c nan --out " + out.string(), "finite", 2);
}

}  // namespace

namespace {

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

TEST_F(Cli, ShardCommandsReachTheJointCalibrationOfTheWholeSeries) {
  const fs::path sim = dir_ / "sim";
  auto o = RunStarcal("simulate --preset tetra3 --frames 12 --stars 60 --out " + sim.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  o = RunStarcal("calibrate " + (sim / "manifest.json").string() + " --distortion-degree 3 --quiet --out " +
                 (dir_ / "whole").string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json whole = ReadJson(dir_ / "whole" / "calibration.json");
  // Three shard manifests: every third frame, detections by absolute path.
  nlohmann::json m = ReadJson(sim / "manifest.json");
  std::vector<std::string> shards;
  for (int s = 0; s < 3; ++s) {
    nlohmann::json shard = m;
    shard["frames"] = nlohmann::json::array();
    for (size_t i = s; i < m["frames"].size(); i += 3) {
      nlohmann::json f = m["frames"][i];
      f["detections"] = (sim / f["detections"].get<std::string>()).string();
      shard["frames"].push_back(f);
    }
    shards.push_back(Write("shard" + std::to_string(s) + ".json", shard.dump()));
  }
  std::string camera = (dir_ / "camera0.json").string();
  o = RunStarcal("shard-start " + shards[0] + " --distortion-degree 3 --out " + camera);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  bool converged = false;
  int steps = 0;
  for (; steps < 10 && !converged; ++steps) {
    std::string reductions;
    for (int s = 0; s < 3; ++s) {
      const std::string r = (dir_ / ("r" + std::to_string(steps) + "_" + std::to_string(s) + ".json")).string();
      o = RunStarcal("shard-reduce " + shards[s] + " --camera " + camera + " --quiet --out " + r);
      ASSERT_EQ(o.exit_code, 0) << o.err;
      reductions += " " + r;
    }
    const std::string next = (dir_ / ("camera" + std::to_string(steps + 1) + ".json")).string();
    o = RunStarcal("shard-step " + camera + reductions + " --out " + next);
    ASSERT_EQ(o.exit_code, 0) << o.err;
    converged = ReadJson(next).at("converged").get<bool>();
    camera = next;
  }
  EXPECT_TRUE(converged);
  EXPECT_LE(steps, 8);
  const nlohmann::json c = ReadJson(camera);
  const double sigma_f_mm = c["sigma"][2].get<double>();
  EXPECT_NEAR(c["parameters"][2].get<double>(), whole["focal_length_mm"].get<double>(), 0.01 * sigma_f_mm);
  EXPECT_NEAR(c["parameters"][0].get<double>(), whole["principal_point_offset_mm"][0].get<double>(),
              0.01 * c["sigma"][0].get<double>());
  EXPECT_NEAR(sigma_f_mm * 1e3, whole["uncertainty"]["focal_length_um"].get<double>(),
              0.05 * whole["uncertainty"]["focal_length_um"].get<double>());
  // A reduction made at another degree, an unknown key, a missing camera: one-line errors.
  const std::string r5 = (dir_ / "r5.json").string(), c5 = (dir_ / "c5.json").string();
  ASSERT_EQ(RunStarcal("shard-start " + shards[0] + " --distortion-degree 5 --out " + c5).exit_code, 0);
  ASSERT_EQ(RunStarcal("shard-reduce " + shards[0] + " --camera " + c5 + " --quiet --out " + r5).exit_code, 0);
  o = RunStarcal("shard-step " + camera + " " + r5 + " --out " + (dir_ / "x.json").string());
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(Lines(o.err), 1) << o.err;
  EXPECT_NE(o.err.find("r5.json: made at another camera's degree"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
  nlohmann::json bad = ReadJson(camera);
  bad["focal"] = 1;
  const std::string bad_camera = Write("bad_camera.json", bad.dump());
  o = RunStarcal("shard-reduce " + shards[0] + " --camera " + bad_camera + " --out " + (dir_ / "y.json").string());
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("bad_camera.json: unknown key 'focal'"), std::string::npos) << o.err;
  o = RunStarcal("shard-reduce " + shards[0] + " --out " + (dir_ / "y.json").string());
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "y.json"));
}

}  // namespace
