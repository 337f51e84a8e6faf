// Hostile inputs (issue 20) given to the real starcal program. Every case runs with a 10 s alarm
// and a 200 MiB address-space limit (run_limited.h) and must end with the documented exit code,
// exactly one line on stderr naming the input and the problem, and nothing left in --out.
// The cases and their measured results are listed in docs/robustness.md.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "run_limited.h"
#include "starcal/camera/camera_json.h"

namespace starcal {
namespace {

namespace fs = std::filesystem;
using testing::LimitedRun;
using testing::RunLimited;

constexpr long kMemoryMib = 200;
constexpr int kSeconds = 10;

class Hostile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() /
            ("starcal_hostile_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Write("det.csv", "x_px,y_px,flux\n100.5,200.25,5000\n300,400,4000\n512,384,3000\n");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(Path(name), std::ios::binary) << text;
    return Path(name);
  }
  // A manifest with one frame; `frame` and `camera`/`top` add or replace keys.
  std::string Manifest(const nlohmann::json& frame = nlohmann::json::object(),
                       const nlohmann::json& camera = nlohmann::json::object(),
                       const nlohmann::json& top = nlohmann::json::object()) const {
    nlohmann::json m = {{"camera", {{"width_px", 1024}, {"height_px", 768}, {"pixel_pitch_um", 6.9},
                                    {"focal_length_mm", 35.0}}},
                        {"frames", {{{"id", "f1"}, {"time_utc", "2016-07-02T21:00:00Z"}, {"detections", "det.csv"}}}}};
    for (auto it = frame.begin(); it != frame.end(); ++it) {
      if (it->is_null()) m["frames"][0].erase(it.key());
      else m["frames"][0][it.key()] = *it;
    }
    for (auto it = camera.begin(); it != camera.end(); ++it) m["camera"][it.key()] = *it;
    for (auto it = top.begin(); it != top.end(); ++it) m[it.key()] = *it;
    return Write("m.json", m.dump(2));
  }
  std::string Calibration() const {
    camera::SensorGeometry sensor{1024, 768, 6.9};
    return Write("cal.json", camera::ToJson(camera::CameraModel::Pinhole(sensor, 35.0, Eigen::Vector2d::Zero())).dump(2));
  }
  LimitedRun Starcal(std::vector<std::string> args, const std::string& stdout_path = "") const {
    args.insert(args.begin(), STARCAL_PROGRAM);
    return RunLimited(args, dir_, kSeconds, kMemoryMib, stdout_path);
  }
  // The acceptance of every case: exit code, within the limits, one stderr line holding every
  // `needle` (the input and the problem), and no output folder left.
  void Expect(const LimitedRun& r, int exit_code, const std::vector<std::string>& needles,
              const std::string& out = "out") const {
    EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << " (14 = the " << kSeconds << " s alarm)\n" << r.err;
    EXPECT_EQ(r.exit_code, exit_code) << r.err;
    EXPECT_LE(r.seconds, kSeconds);
    EXPECT_LE(r.max_rss_kib, kMemoryMib * 1024);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("starcal: ", 0), 0u) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "'" << n << "' not in: " << r.err;
    if (!out.empty()) {
      EXPECT_FALSE(fs::exists(Path(out))) << Path(out) << " left behind";
    }
  }

  std::string dir_;
};

// --- special files and sizes (core/atomic_file.h CheckInputFile, ReadFile) ---

TEST_F(Hostile, ManifestIsDevZero) {
  Expect(Starcal({"identify", "/dev/zero", "--out", "out"}), 1, {"/dev/zero: is a device, not a regular file"});
}

TEST_F(Hostile, ManifestIsFifo) {
  ASSERT_EQ(::mkfifo(Path("m.fifo").c_str(), 0644), 0);
  Expect(Starcal({"calibrate", "m.fifo", "--out", "out"}), 1, {"m.fifo: is a FIFO, not a regular file"});
}

TEST_F(Hostile, ManifestIsFolder) {
  fs::create_directories(Path("folder.json"));
  Expect(Starcal({"analyse", "folder.json", "--out", "out"}), 1, {"folder.json: is a folder, not a file"});
}

TEST_F(Hostile, ManifestInSymlinkLoop) {
  fs::create_symlink("loop_b", Path("loop_a"));
  fs::create_symlink("loop_a", Path("loop_b"));
  Expect(Starcal({"identify", "loop_a", "--out", "out"}), 1, {"loop_a: symlink loop"});
}

TEST_F(Hostile, ManifestOf2GiBIsRefusedBeforeReading) {
  { std::ofstream(Path("huge.json")) << "{"; }
  fs::resize_file(Path("huge.json"), 2ull << 30);  // sparse: no disk used
  Expect(Starcal({"identify", "huge.json", "--out", "out"}), 1, {"huge.json: 2 GiB is more than the 1 GiB"});
}

TEST_F(Hostile, DetectionsAreFifo) {
  ASSERT_EQ(::mkfifo(Path("det.fifo").c_str(), 0644), 0);
  Expect(Starcal({"identify", Manifest({{"detections", "det.fifo"}}), "--out", "out"}), 1,
         {"m.json: frames[0].detections:", "det.fifo' is a FIFO, not a regular file"});
}

TEST_F(Hostile, DetectionsAreDevZero) {
  Expect(Starcal({"calibrate", Manifest({{"detections", "/dev/zero"}}), "--out", "out"}), 1,
         {"frames[0].detections: '/dev/zero' is a device"});
}

TEST_F(Hostile, DetectionsInSymlinkLoop) {
  fs::create_symlink("loop_b.csv", Path("loop_a.csv"));
  fs::create_symlink("loop_a.csv", Path("loop_b.csv"));
  Expect(Starcal({"identify", Manifest({{"detections", "loop_a.csv"}}), "--out", "out"}), 1,
         {"frames[0].detections:", "loop_a.csv' symlink loop"});
}

TEST_F(Hostile, ImageIsFolder) {
  fs::create_directories(Path("frame.fits"));
  Expect(Starcal({"detect", Manifest({{"detections", nullptr}, {"image", "frame.fits"}}), "--out", "out", "--quiet"}), 1,
         {"frames[0].image:", "frame.fits' is a folder, not a file"});
}

TEST_F(Hostile, CalibrationIsFifo) {
  ASSERT_EQ(::mkfifo(Path("cal.fifo").c_str(), 0644), 0);
  Expect(Starcal({"attitude", Manifest(), "--calibration", "cal.fifo", "--out", "out"}), 2,
         {"cal.fifo: is a FIFO, not a regular file"});
}

TEST_F(Hostile, PixelsCsvIsDevZero) {
  Expect(Starcal({"map", "--calibration", Calibration(), "--pixels", "/dev/zero", "--out", "out"}), 1,
         {"/dev/zero: is a device"});
}

// --- image dimensions against the memory budget (image/image.h CheckImageBudget) ---

// 110 bytes: a little-endian TIFF whose header claims 16000 x 16000 16-bit pixels in one strip.
std::string TinyTiffClaiming(uint32_t width, uint32_t height) {
  std::string b = std::string("II*\0", 4);
  auto u16 = [&b](uint16_t v) { b.push_back(char(v & 0xff)), b.push_back(char(v >> 8)); };
  auto u32 = [&b](uint32_t v) { for (int i = 0; i < 4; ++i) b.push_back(char((v >> (8 * i)) & 0xff)); };
  u32(8);
  const std::vector<std::array<uint32_t, 3>> entries = {  // tag, type (3 short, 4 long), value
      {256, 4, width}, {257, 4, height}, {258, 3, 16}, {259, 3, 1}, {262, 3, 1},
      {273, 4, 8}, {278, 4, height}, {279, 4, width * 2 * height}};
  u16(static_cast<uint16_t>(entries.size()));
  for (const auto& e : entries) {
    u16(static_cast<uint16_t>(e[0])), u16(static_cast<uint16_t>(e[1])), u32(1);
    if (e[1] == 3) u16(static_cast<uint16_t>(e[2])), u16(0);
    else u32(e[2]);
  }
  u32(0);
  return b;
}

TEST_F(Hostile, TiffHeaderClaiming16000SquareIsRefusedBeforeAllocating) {
  Write("big.tif", TinyTiffClaiming(16000, 16000));
  Expect(Starcal({"detect", Manifest({{"detections", nullptr}, {"image", "big.tif"}}), "--out", "out", "--quiet"}), 1,
         {"big.tif: image of 16000 x 16000 px is larger than the 64 Mpx"});
}

void PutChunk(std::string* png, const char* type, const std::string& data) {
  const uint32_t n = static_cast<uint32_t>(data.size());
  for (int i = 3; i >= 0; --i) png->push_back(char((n >> (8 * i)) & 0xff));
  const std::string body = std::string(type, 4) + data;
  *png += body;
  const uint32_t crc = crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()));
  for (int i = 3; i >= 0; --i) png->push_back(char((crc >> (8 * i)) & 0xff));
}

// A real PNG of 16000 x 16000 RGB 8-bit zeros (~0.75 MB; it inflates to 0.77 GB). Made fast:
// deflate resets at a full flush, so 100 rows compressed after a full flush give the same bytes
// every time; the stream is the first block, 159 copies of the second, a final empty static
// block (03 00) and the Adler-32 of n zero bytes (a = 1, b = n mod 65521).
std::string PngBomb() {
  const uint32_t width = 16000, height = 16000, rows_per_block = 100;
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  for (uint32_t v : {width, height})
    for (int i = 3; i >= 0; --i) ihdr.push_back(char((v >> (8 * i)) & 0xff));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, filter 0, no interlace
  PutChunk(&png, "IHDR", ihdr);
  z_stream z = {};
  deflateInit(&z, Z_BEST_COMPRESSION);
  const std::string rows(static_cast<size_t>(1 + 3 * width) * rows_per_block, '\0');  // filter byte + samples
  auto block = [&z, &rows]() {
    std::string out;
    std::vector<char> buffer(1 << 20);
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(rows.data()));
    z.avail_in = static_cast<uInt>(rows.size());
    do {
      z.next_out = reinterpret_cast<Bytef*>(buffer.data());
      z.avail_out = static_cast<uInt>(buffer.size());
      deflate(&z, Z_FULL_FLUSH);
      out.append(buffer.data(), buffer.size() - z.avail_out);
    } while (z.avail_out == 0);
    return out;
  };
  std::string idat = block();  // zlib header + the first block
  const std::string repeated = block();
  deflateEnd(&z);
  for (uint32_t b = 1; b < height / rows_per_block; ++b) idat += repeated;
  idat += std::string("\x03\x00", 2);
  const uint64_t n = static_cast<uint64_t>(1 + 3 * width) * height;
  const uint32_t adler = (static_cast<uint32_t>(n % 65521) << 16) | 1u;
  for (int i = 3; i >= 0; --i) idat.push_back(char((adler >> (8 * i)) & 0xff));
  PutChunk(&png, "IDAT", idat);
  PutChunk(&png, "IEND", "");
  return png;
}

TEST_F(Hostile, SmallPngInflatingTo770MBIsRefusedBeforeDecoding) {
  const std::string png = PngBomb();
  ASSERT_LT(png.size(), 2u << 20);
  Write("bomb.png", png);
  Expect(Starcal({"detect", Manifest({{"detections", nullptr}, {"image", "bomb.png"}}), "--out", "out", "--quiet"}), 1,
         {"bomb.png: image of 16000 x 16000 px is larger"});
}

TEST_F(Hostile, SimulateImagesOf60000SquareIsRefusedUpFront) {
  Expect(Starcal({"simulate", "--images", "--width-px", "60000", "--height-px", "60000", "--frames", "1", "--out", "out"}),
         2, {"simulate: image of 60000 x 60000 px is larger than the 64 Mpx"});
}

// --- manifests (series/manifest.cc, manifest_keys.cc) ---

TEST_F(Hostile, UnknownFrameKeyIsNamedWithWhere) {
  Expect(Starcal({"identify", Manifest({{"focal_lenght_mm", 35}}), "--out", "out"}), 1,
         {"m.json: frames[0].focal_lenght_mm: unknown key"});
}

TEST_F(Hostile, UnknownCameraKeySuggestsTheSpelling) {
  Expect(Starcal({"calibrate", Manifest({}, {{"focal_lenght_mm", 35}}), "--out", "out"}), 1,
         {"m.json: camera.focal_lenght_mm: unknown key (did you mean 'focal_length_mm'?)"});
}

TEST_F(Hostile, FrameWithImageAndDetectionsIsAConflict) {
  Write("frame.png", "not read");
  Expect(Starcal({"identify", Manifest({{"image", "frame.png"}}), "--out", "out"}), 1,
         {"m.json: frames[0].detections: conflicts with 'image'"});
}

TEST_F(Hostile, NegativeExposureIsNamed) {
  Expect(Starcal({"identify", Manifest({{"exposure_ms", -5}}), "--out", "out"}), 1,
         {"m.json: frames[0].exposure_ms: -5 is outside [0, 86400000]"});
}

TEST_F(Hostile, FocalLength1e308IsNamed) {
  Expect(Starcal({"calibrate", Manifest({}, {{"focal_length_mm", 1e308}}), "--out", "out"}), 1,
         {"m.json: camera.focal_length_mm: 1e+308 mm is outside"});
}

TEST_F(Hostile, MaxMagnitudeMinus5IsNamed) {
  Expect(Starcal({"identify", Manifest({}, {}, {{"catalog", {{"max_magnitude", -5}}}}), "--out", "out"}), 1,
         {"m.json: catalog.max_magnitude: -5 is outside [2, 20]"});
}

// --- options validated before any work; failed commands leave nothing ---

TEST_F(Hostile, MistypedSubcommandIsNamedWithTheList) {
  Expect(Starcal({"calbrate", "m.json"}), 2, {"unknown subcommand 'calbrate' (one of: simulate, identify, calibrate"});
}

TEST_F(Hostile, RunGrid0x0IsRefusedBeforeTheWork) {
  Expect(Starcal({"run", Manifest(), "--out", "out", "--grid", "0x0"}), 2, {"--grid 0x0: columns and rows must be in [1, 1000]"});
}

TEST_F(Hostile, RunTruthGarbageIsRefusedBeforeTheWork) {
  Write("truth.json", "garbage");
  Expect(Starcal({"run", Manifest(), "--out", "out", "--truth", "truth.json"}), 2, {"truth.json: not valid truth JSON"});
}

TEST_F(Hostile, RunDesignGridBadFileIsRefusedBeforeTheWork) {
  Write("design.csv", "x_px,y_px,dx_um\n1,2,3\n");
  Expect(Starcal({"run", Manifest(), "--out", "out", "--design-grid", "design.csv"}), 2,
         {"design.csv: missing column 'dy_um'"});
}

// SPEC section 6: exit code 3 when nothing could be identified (three detections cannot be).
// Loads the default catalogue: skipped without it.
TEST_F(Hostile, AttitudeWithNoUsableFrameExits3) {
  const LimitedRun r = Starcal({"attitude", Manifest(), "--calibration", Calibration(), "--out", "out", "--quiet"});
  if (r.exit_code == 1 && r.err.find("catalog") != std::string::npos) GTEST_SKIP() << "no catalogue: " << r.err;
  Expect(r, 3, {"m.json: no frame could be identified (1 frames; first: frame f1: unidentified"});
}

// The same from identify (one line), calibrate and run (each skipped frame's line before it):
// exit 3 and nothing left in --out, not even run's resume cache. Not a hostile input: the
// budget of a real identification (catalogue and pattern database), 60 s.
TEST_F(Hostile, IdentifyCalibrateRunWithNoIdentifiableFrameExit3) {
  for (const char* command : {"identify", "calibrate", "run"}) {
    const LimitedRun r = RunLimited({STARCAL_PROGRAM, command, Manifest(), "--out", "out", "--quiet"}, dir_, 60, kMemoryMib);
    if (r.exit_code == 1 && r.err.find("catalog") != std::string::npos) GTEST_SKIP() << "no catalogue: " << r.err;
    if (r.err.find("Plotly") != std::string::npos) continue;  // run without Plotly.js: refused before the work
    EXPECT_EQ(r.exit_code, 3) << command << ": " << r.err;
    const std::string last_line = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
    EXPECT_EQ(last_line.rfind("starcal: " + Path("m.json") + ": no frame could be identified (1 frames; first: frame f1: unidentified", 0), 0u)
        << command << ": " << r.err;
    if (std::string(command) == "identify") EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(Path("out"))) << command << " left " << Path("out");
  }
}

// Detection options where no detection runs (the frames are detections CSVs): refused, exit 2.
TEST_F(Hostile, DetectionOptionsOnDetectionsFramesAreRefused) {
  for (const char* command : {"identify", "calibrate", "run"}) {
    const LimitedRun r = Starcal({command, Manifest(), "--out", "out", "--threshold-sigma", "4", "--min-snr", "10"});
    if (r.err.find("Plotly") != std::string::npos) continue;  // run without Plotly.js: refused before the work
    Expect(r, 2, {"--threshold-sigma, --min-snr: frame f1 of ", "m.json gives detections, not an image, so detection does not run"});
    const LimitedRun map = Starcal({command, Manifest(), "--out", "out", "--no-hot-pixel-map"});
    if (map.err.find("Plotly") != std::string::npos) continue;
    Expect(map, 2, {"--no-hot-pixel-map: frame f1 of ", "m.json gives detections, not an image"});
  }
}

// A series far larger than any machine's memory (20,000 frames of 30,000 stars: ~360 GB by the
// estimate of pipeline/memory_estimate.h) is refused before any work, naming what it needs. (The
// 100,000-frame manifest of docs/performance.md takes 3.4 s and 134 MB the same way; under ASan
// its reading alone exceeds this suite's 200 MiB.)
TEST_F(Hostile, SeriesFarLargerThanTheMemoryIsRefusedUpFrontWithTheMemoryNeeded) {
  std::string rows = "x_px,y_px,flux\n";
  for (int k = 0; k < 30000; ++k)
    rows += fmt::format("{:.3f},{:.3f},{}\n", 10.0 + 0.02 * k, 20.0 + 0.015 * k, 50000 - k);
  Write("d30000.csv", rows);
  nlohmann::json frames = nlohmann::json::array();
  for (int i = 0; i < 20000; ++i)
    frames.push_back({{"id", "f" + std::to_string(i)}, {"time_utc", "2016-07-02T21:00:00Z"}, {"detections", "d30000.csv"}});
  Manifest(nlohmann::json::object(), nlohmann::json::object(), {{"frames", frames}});
  // (`run` takes the same path, tools/starcal/run_calibrate.cc: RunCalibration.)
  const LimitedRun r = Starcal({"calibrate", Path("m.json"), "--out", "out"});
  Expect(r, 1, {"m.json: calibrating 20000 frames (~600000000 stars) needs about 204.1 GB, more than the"});
}

TEST_F(Hostile, MapOnAFullStdoutFails) {
  Write("p.csv", "x_px,y_px\n1,2\n3,4\n");
  Expect(Starcal({"map", "--calibration", Calibration(), "--pixels", "p.csv"}, "/dev/full"), 1,
         {"standard output: write error: No space left on device"}, "");
}

// A full disk while `calibrate` writes its outputs: calibration.json and frames.csv fit under
// the file-size limit, stars.csv does not; the failed command must leave none of them. Needs
// the catalogue (simulate, calibrate), so it runs with a larger memory limit (not a hostile
// input: the budget of a real calibration).
TEST_F(Hostile, FullDiskDuringCalibrateLeavesNoPartialSet) {
  const LimitedRun sim = RunLimited({STARCAL_PROGRAM, "simulate", "--preset", "tetra3", "--frames", "6",
                                     "--stars", "60", "--step-deg", "15", "--seed", "11", "--out", "sim"}, dir_, 60, 4096);
  if (sim.exit_code != 0 && sim.err.find("catalog") != std::string::npos) GTEST_SKIP() << "no catalogue: " << sim.err;
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const LimitedRun ref = RunLimited({STARCAL_PROGRAM, "calibrate", "sim/manifest.json", "--out", "ref", "--quiet", "--distortion-degree", "3"}, dir_, 60, 4096);
  ASSERT_EQ(ref.exit_code, 0) << ref.err;
  const auto size = [this](const std::string& f) { return static_cast<long>(fs::file_size(Path("ref/" + f))); };
  const long limit_kib = std::max(size("calibration.json"), size("frames.csv")) / 1024 + 1;
  ASSERT_LT(limit_kib * 1024, size("stars.csv")) << "stars.csv must be the file that does not fit";
  const LimitedRun r = RunLimited({STARCAL_PROGRAM, "calibrate", "sim/manifest.json", "--out", "out", "--quiet", "--distortion-degree", "3"}, dir_,
                                  60, 4096, "", limit_kib);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("stars.csv: cannot write: File too large"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(Path("out"))) << "calibrate left a partial set of outputs";
}

}  // namespace
}  // namespace starcal
