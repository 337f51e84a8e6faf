// starcal export end to end: the program writes every format from a calibration.json, the
// FITS-SIP header of a frames.csv frame maps pixels like the model + attitude, and bad inputs
// give one line on stderr and a non-zero exit code.
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <regex>

#include <nlohmann/json.hpp>

#include "export_test_cameras.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/core/rotation.h"

namespace starcal::exports {
namespace {

struct ProgramRun {
  int exit_code;
  std::string err;
};

ProgramRun Starcal(const std::string& dir, const std::string& args) {
  const std::string command = std::string(STARCAL_PROGRAM) + " " + args + " 2> " + dir + "/stderr.txt";
  const int status = std::system(command.c_str());
  return {WEXITSTATUS(status), ReadFile(dir + "/stderr.txt")};
}

class ExportCli : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest may run the tests of this file in parallel.
    dir_ = ::testing::TempDir() + "/starcal_export_cli_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    MakeDirectories(dir_);
    model_ = testing::OgvtPolynomial(5, 31, 3.0);
    nlohmann::json cal = camera::ToJson(model_);
    cal["temperature_model"] = {{"type", "none"}};
    WriteFileAtomic(dir_ + "/calibration.json", cal.dump(2));
    q_ = CamFromIcrsFromPointing(Pointing{2.1, 0.35, 0.8});
    WriteFileAtomic(dir_ + "/frames.csv",
                    "frame_id,series,time_utc,qw,qx,qy,qz\n"
                    "a,s,2016-07-02T21:00:00.000Z,1,0,0,0\n" +
                        fmt_row("b", q_));
  }
  static std::string fmt_row(const std::string& id, const Eigen::Quaterniond& q) {
    char line[256];
    std::snprintf(line, sizeof line, "%s,s,2016-07-02T21:00:04.000Z,%.17g,%.17g,%.17g,%.17g\n", id.c_str(), q.w(),
                  q.x(), q.y(), q.z());
    return line;
  }
  std::string dir_;
  camera::CameraModel model_;
  Eigen::Quaterniond q_;
};

TEST_F(ExportCli, EveryFormatIsWritten) {
  const std::string cal = dir_ + "/calibration.json";
  ProgramRun r = Starcal(dir_, "export --calibration " + cal + " --format json --out " + dir_ + "/camera.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const camera::CameraModel back =
      camera::CameraModelFromJson(nlohmann::json::parse(ReadFile(dir_ + "/camera.json")), "camera.json");
  EXPECT_EQ(back.focal_length_mm, model_.focal_length_mm);
  EXPECT_EQ(back.du_coeffs_um, model_.du_coeffs_um);

  r = Starcal(dir_, "export --calibration " + cal + " --format opencv --out " + dir_ + "/camera.yml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string yml = ReadFile(dir_ + "/camera.yml");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(yml, m, std::regex("\\nfit_max_px: (\\S+)")));
  EXPECT_GT(std::stod(m[1]), 0.0);
  EXPECT_LT(std::stod(m[1]), 1.0);

  r = Starcal(dir_, "export --calibration " + cal + " --format c-header --prefix ogvt --out " + dir_ + "/ogvt.h");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir_ + "/ogvt.h").find("static inline void ogvt_direction_from_pixel("), std::string::npos);

  r = Starcal(dir_, "export --calibration " + cal + " --format fits-sip --frames-csv " + dir_ +
                        "/frames.csv --frame-id b --out " + dir_ + "/b.fits");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string fits = ReadFile(dir_ + "/b.fits");
  EXPECT_EQ(fits.size() % 2880, 0u);
  EXPECT_NE(fits.find("FRAMEID = 'b       '"), std::string::npos);
  EXPECT_NE(fits.find("DATE-OBS= '2016-07-02T21:00:04.000'"), std::string::npos);
  // CRVAL is the boresight of frame b, read from the card.
  ASSERT_TRUE(std::regex_search(fits, m, std::regex("CRVAL1  = +(\\S+)")));
  EXPECT_NEAR(std::stod(m[1]), 2.1 * 180 / M_PI, 1e-9);
  // The program's own statement of the forward error.
  ASSERT_TRUE(std::regex_search(r.err, m, std::regex("forward max (\\S+) px")));
  EXPECT_LT(std::stod(m[1]), 0.01);
}

TEST_F(ExportCli, BadInputsGiveOneLine) {
  WriteFileAtomic(dir_ + "/broken.json", "{\"image_size_px\": [5120, 3840], \"pixel_pitch_um\": -1}");
  WriteFileAtomic(dir_ + "/garbage.json", "not json at all");
  const std::string out = " --out " + dir_ + "/x.out";
  for (const std::string& args :
       {"export --calibration " + dir_ + "/broken.json --format json" + out,
        "export --calibration " + dir_ + "/garbage.json --format opencv" + out,
        "export --calibration " + dir_ + "/calibration.json --format fits-sip" + out,
        "export --calibration " + dir_ + "/calibration.json --format fits-sip --frames-csv " + dir_ +
            "/frames.csv --frame-id zz" + out,
        "export --calibration " + dir_ + "/calibration.json --format fits-sip --frames-csv " + dir_ +
            "/frames.csv" + out}) {
    const ProgramRun r = Starcal(dir_, args);
    // fits-sip without --frames-csv is a wrong combination of options: exit code 2 (SPEC section 6).
    const bool wrong_options = args.find("fits-sip") != std::string::npos && args.find("--frames-csv") == std::string::npos;
    EXPECT_EQ(r.exit_code, wrong_options ? 2 : 1) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("starcal: ", 0), 0u) << r.err;
  }
  EXPECT_NE(Starcal(dir_, "export --calibration " + dir_ + "/broken.json --format json" + out).err.find("broken.json"),
            std::string::npos);
  const ProgramRun bad_format = Starcal(dir_, "export --calibration " + dir_ + "/calibration.json --format png" + out);
  EXPECT_EQ(bad_format.exit_code, 2);
  EXPECT_EQ(std::count(bad_format.err.begin(), bad_format.err.end(), '\n'), 1);
}

// A flipped calibration through the programs: `starcal map` maps the mirrored pixels to the
// directions the normal calibration gives the originals, `export --format json` keeps the
// parity, and the FITS-SIP header of a frame maps pixels as `map` + the frame's attitude.
TEST_F(ExportCli, FlippedCalibrationMapsMirroredPixelsAndItsExportsAgree) {
  camera::CameraModel flipped = model_;
  flipped.sensor.parity = Parity::kFlipped;
  nlohmann::json cal = camera::ToJson(flipped);
  cal["temperature_model"] = {{"type", "none"}};
  const std::string flipped_cal = dir_ + "/flipped.json";
  WriteFileAtomic(flipped_cal, cal.dump(2));
  std::string pixels = "x_px,y_px\n", mirrored = "x_px,y_px\n";
  const auto grid = camera::PixelGridPx(model_.sensor, 9, 7);
  for (const auto& px : grid) {
    pixels += std::to_string(px.x()) + "," + std::to_string(px.y()) + "\n";
    mirrored += std::to_string(5119.0 - px.x()) + "," + std::to_string(px.y()) + "\n";
  }
  WriteFileAtomic(dir_ + "/pixels.csv", pixels);
  WriteFileAtomic(dir_ + "/mirrored.csv", mirrored);
  ProgramRun r = Starcal(dir_, "map --calibration " + dir_ + "/calibration.json --pixels " + dir_ +
                                   "/pixels.csv --out " + dir_ + "/normal_dirs.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Starcal(dir_, "map --calibration " + flipped_cal + " --pixels " + dir_ + "/mirrored.csv --out " + dir_ +
                        "/flipped_dirs.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto directions = [](const std::string& path) {
    const CsvTable t = CsvTable::Read(path);
    std::vector<Eigen::Vector3d> d;
    for (size_t k = 0; k < t.num_rows(); ++k)
      d.emplace_back(t.Number(k, t.Column("X")), t.Number(k, t.Column("Y")), t.Number(k, t.Column("Z")));
    return d;
  };
  const auto normal_dirs = directions(dir_ + "/normal_dirs.csv"), flipped_dirs = directions(dir_ + "/flipped_dirs.csv");
  ASSERT_EQ(normal_dirs.size(), grid.size());
  ASSERT_EQ(flipped_dirs.size(), grid.size());
  for (size_t k = 0; k < grid.size(); ++k) EXPECT_LT((normal_dirs[k] - flipped_dirs[k]).norm(), 1e-12) << k;

  r = Starcal(dir_, "export --calibration " + flipped_cal + " --format json --out " + dir_ + "/flipped_camera.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(camera::CameraModelFromJson(nlohmann::json::parse(ReadFile(dir_ + "/flipped_camera.json")), "camera.json")
                .sensor.parity,
            Parity::kFlipped);
  r = Starcal(dir_, "export --calibration " + flipped_cal + " --format fits-sip --frames-csv " + dir_ +
                        "/frames.csv --frame-id b --out " + dir_ + "/b.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.err, m, std::regex("forward max (\\S+) px")));
  EXPECT_LT(std::stod(m[1]), 0.01);
  r = Starcal(dir_, "export --calibration " + flipped_cal + " --format c-header --out " + dir_ + "/f.h");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir_ + "/f.h").find("_PARITY_FLIPPED 1"), std::string::npos);
}

}  // namespace
}  // namespace starcal::exports
