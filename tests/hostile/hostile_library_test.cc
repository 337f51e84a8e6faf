// The library's side of the hostile inputs (issue 20): input files checked before reading,
// manifest keys, a BOM in a detections CSV, the image memory budget, output sets.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"
#include "starcal/core/output_set.h"
#include "starcal/image/image.h"
#include "starcal/image/image_budget.h"
#include "starcal/image/image_io.h"
#include "starcal/series/detections_csv.h"
#include "starcal/series/manifest.h"
#include "starcal/series/manifest_keys.h"

namespace starcal {
namespace {

namespace fs = std::filesystem;

class HostileLibrary : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("starcal_hostile_lib_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) const {
    fs::create_directories(fs::path(dir_ + "/" + name).parent_path());
    std::ofstream(dir_ + "/" + name, std::ios::binary) << text;
    return dir_ + "/" + name;
  }
  std::string dir_;
};

std::string ProblemOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(HostileLibrary, CheckInputFileNamesEveryKindOfSpecialFile) {
  EXPECT_EQ(CheckInputFile(Write("a.txt", "12345")), 5u);
  EXPECT_EQ(ProblemOf([&] { CheckInputFile(dir_); }), dir_ + ": is a folder, not a file");
  ASSERT_EQ(::mkfifo((dir_ + "/fifo").c_str(), 0644), 0);
  EXPECT_EQ(ProblemOf([&] { CheckInputFile(dir_ + "/fifo"); }), dir_ + "/fifo: is a FIFO, not a regular file");
  EXPECT_EQ(ProblemOf([&] { CheckInputFile("/dev/zero"); }), "/dev/zero: is a device, not a regular file");
  fs::create_symlink("b", dir_ + "/a");
  fs::create_symlink("a", dir_ + "/b");
  EXPECT_NE(ProblemOf([&] { CheckInputFile(dir_ + "/a"); }).find("symlink loop"), std::string::npos);
  fs::create_symlink("nowhere", dir_ + "/dangling");
  EXPECT_NE(ProblemOf([&] { CheckInputFile(dir_ + "/dangling"); }).find("broken symlink"), std::string::npos);
  EXPECT_EQ(ProblemOf([&] { CheckInputFile(dir_ + "/missing"); }), dir_ + "/missing: does not exist");
}

TEST_F(HostileLibrary, ReadFileRefusesAFileOverItsLimitBeforeReading) {
  const std::string p = Write("big.txt", std::string(1000, 'x'));
  EXPECT_EQ(ReadFileUpTo(p, 1000).size(), 1000u);
  EXPECT_EQ(ProblemOf([&] { ReadFileUpTo(p, 999); }), p + ": 1000 bytes is more than the 999 bytes an input file may have");
}

TEST_F(HostileLibrary, DetectionsCsvWithAByteOrderMarkReadsLikeWithout) {
  const std::string text = "x_px,y_px,flux\n1.5,2.5,100\n";
  const auto plain = series::ParseDetectionsCsv(text, "plain.csv");
  const auto bom = series::ParseDetectionsCsv("\xEF\xBB\xBF" + text, "bom.csv");
  ASSERT_EQ(bom.size(), 1u);
  EXPECT_EQ(bom[0].x_px, plain[0].x_px);
  EXPECT_EQ(bom[0].flux, 100.0);
}

nlohmann::json MinimalManifest() {
  return {{"camera", {{"width_px", 1024}, {"height_px", 768}, {"pixel_pitch_um", 6.9}, {"focal_length_mm", 35.0}}},
          {"frames", {{{"id", "f1"}, {"time_utc", "2016-07-02T21:00:00Z"}, {"detections", "det.csv"}}}}};
}

TEST_F(HostileLibrary, UnknownKeysAreErrorsOrWithLenientWarnings) {
  Write("det.csv", "x_px,y_px,flux\n1,2,3\n");
  nlohmann::json m = MinimalManifest();
  m["frames"][0]["pointing_hint"] = {{"ra_deg", 10}, {"dec_deg", 20}, {"rol_deg", 3}};
  m["site_"] = 1;
  const std::string text = m.dump();
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(text, "m.json", dir_); }),
            "m.json: site_: unknown key (did you mean 'site'?)");
  m.erase("site_");
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(m.dump(), "m.json", dir_); }),
            "m.json: frames[0].pointing_hint.rol_deg: unknown key (did you mean 'roll_deg'?)");
  series::ManifestOptions lenient;
  lenient.lenient = true;
  const series::Manifest read = series::ParseManifest(m.dump(), "m.json", dir_, lenient);
  ASSERT_EQ(read.warnings.size(), 1u);
  EXPECT_NE(read.warnings[0].find("frames[0].pointing_hint.rol_deg: unknown key"), std::string::npos);
  EXPECT_DOUBLE_EQ(read.frames[0].pointing_hint->roll_rad, 0.0);  // the misspelt key had no effect
}

// Every key starcal's own writer (ManifestToJson: simulate, detect) emits reads back strictly.
TEST_F(HostileLibrary, WhatStarcalWritesReadsBackStrictly) {
  Write("det.csv", "x_px,y_px,flux\n1,2,3\n");
  nlohmann::json m = MinimalManifest();
  m["site"] = {{"latitude_deg", 55.7}, {"longitude_deg", 37.6}, {"height_m", 200}, {"pressure_hpa", 990},
               {"temperature_c", 20}, {"relative_humidity", 0.5}, {"wavelength_um", 0.65}};
  m["velocity_km_s"] = {1, 2, 3};
  m["provenance_note"] = "written by scripts/real_tetra3_manifest.py";
  m["catalog"] = {{"max_magnitude", 8.0}, {"pattern_database", "db.bin"}};
  m["frames"][0]["series"] = "s01";
  m["frames"][0]["exposure_ms"] = 1000;
  m["frames"][0]["temperatures_c"] = {{"T4", 21.0}};
  m["frames"][0]["platform_angle_deg"] = 15.0;
  m["frames"][0]["pointing_hint"] = {{"ra_deg", 10}, {"dec_deg", 20}, {"roll_deg", 3}};
  m["frames"][0]["velocity_km_s"] = {4, 5, 6};
  const series::Manifest read = series::ParseManifest(m.dump(), "m.json", dir_);
  const nlohmann::json written = series::ManifestToJson(read, dir_);
  const series::Manifest again = series::ParseManifest(written.dump(), "written.json", dir_);
  EXPECT_TRUE(again.warnings.empty());
  EXPECT_EQ(again.frames[0].exposure_ms, 1000);
  EXPECT_EQ(written["provenance_note"], m["provenance_note"]);
}

// camera.bad_pixel_mask (issue 17): read relative to the manifest, of the sensor's size, its
// non-zero pixels bad; a missing file or a wrong size is one line naming the key and the file.
TEST_F(HostileLibrary, BadPixelMaskIsReadAndCheckedAgainstTheSensor) {
  Write("det.csv", "x_px,y_px,flux\n1,2,3\n");
  nlohmann::json m = MinimalManifest();
  m["camera"]["bad_pixel_mask"] = "mask.fits";
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(m.dump(), "m.json", dir_); }).rfind("m.json: camera.bad_pixel_mask: '" + dir_ + "/mask.fits'", 0), 0u);
  image::Image small(100, 80, image::PixelFormat::kUint16);
  image::WriteFits16(dir_ + "/mask.fits", small);
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(m.dump(), "m.json", dir_); }),
            "m.json: camera.bad_pixel_mask: '" + dir_ + "/mask.fits': bad-pixel mask is 100 x 80 px, the camera 1024 x 768");
  image::Image mask(1024, 768, image::PixelFormat::kUint16);
  mask.set(3, 4, 1);
  mask.set(1023, 767, 65535);
  image::WriteFits16(dir_ + "/mask.fits", mask);
  const series::Manifest read = series::ParseManifest(m.dump(), "m.json", dir_);
  ASSERT_NE(read.camera.bad_pixel_mask, nullptr);
  EXPECT_EQ(read.camera.bad_pixel_mask->count(), 2);
  EXPECT_TRUE(read.camera.bad_pixel_mask->at(3, 4));
  EXPECT_TRUE(read.camera.bad_pixel_mask->at(1023, 767));
  EXPECT_FALSE(read.camera.bad_pixel_mask->at(4, 3));
  // Written back relative to the folder, and read again.
  const nlohmann::json written = series::ManifestToJson(read, dir_);
  EXPECT_EQ(written["camera"]["bad_pixel_mask"], "mask.fits");
  EXPECT_EQ(series::ParseManifest(written.dump(), "w.json", dir_).camera.bad_pixel_mask->count(), 2);
}

// camera.dark_frame and camera.channel (issue 21): the dark frame is read relative to the
// manifest (with the channel), of the sensor's size, all finite; a missing file, a wrong size
// or a bad channel name is one line naming the key (and the file).
TEST_F(HostileLibrary, DarkFrameAndChannelAreReadAndChecked) {
  Write("det.csv", "x_px,y_px,flux\n1,2,3\n");
  nlohmann::json m = MinimalManifest();
  m["camera"]["dark_frame"] = "dark.fits";
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(m.dump(), "m.json", dir_); }).rfind("m.json: camera.dark_frame: '" + dir_ + "/dark.fits'", 0), 0u);
  image::WriteFits16(dir_ + "/dark.fits", image::Image(100, 80, image::PixelFormat::kUint16));
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(m.dump(), "m.json", dir_); }),
            "m.json: camera.dark_frame: '" + dir_ + "/dark.fits': dark frame is 100 x 80 px, the camera 1024 x 768");
  image::Image dark(1024, 768, image::PixelFormat::kUint16);
  dark.set(3, 4, 17);
  dark.set(1023, 767, 65535);
  image::WriteFits16(dir_ + "/dark.fits", dark);
  m["camera"]["channel"] = "green";
  const series::Manifest read = series::ParseManifest(m.dump(), "m.json", dir_);
  ASSERT_NE(read.camera.dark_frame, nullptr);
  EXPECT_EQ(read.camera.dark_frame->format(), image::PixelFormat::kFloat32);
  EXPECT_EQ(read.camera.dark_frame->at(3, 4), 17.0);
  EXPECT_EQ(read.camera.dark_frame->at(1023, 767), 65535.0);
  EXPECT_EQ(read.camera.dark_frame->at(4, 3), 0.0);
  EXPECT_EQ(read.camera.channel, image::ColourChannel::kGreen);
  const nlohmann::json written = series::ManifestToJson(read, dir_);
  EXPECT_EQ(written["camera"]["dark_frame"], "dark.fits");
  EXPECT_EQ(written["camera"]["channel"], "green");
  const series::Manifest again = series::ParseManifest(written.dump(), "w.json", dir_);
  EXPECT_EQ(again.camera.channel, image::ColourChannel::kGreen);
  EXPECT_EQ(again.camera.dark_frame->at(3, 4), 17.0);
  m["camera"]["channel"] = "Green";
  EXPECT_EQ(ProblemOf([&] { series::ParseManifest(m.dump(), "m.json", dir_); }),
            "m.json: camera.channel: 'Green' is not one of sum, red, green, blue");
  m["camera"]["channel"] = "sum";
  EXPECT_EQ(series::ParseManifest(m.dump(), "m.json", dir_).camera.channel, image::ColourChannel::kSum);
  EXPECT_FALSE(series::ManifestToJson(series::ParseManifest(m.dump(), "m.json", dir_), dir_)["camera"].contains("channel"));
}

TEST_F(HostileLibrary, ImageBudgetIsCheckedWithoutOverflow) {
  EXPECT_NO_THROW(image::CheckImageBudget("a", 8192, 8192, 4));     // 256 MiB
  EXPECT_NE(ProblemOf([] { image::CheckImageBudget("a", 8192, 8192, 10); }).find("needs 640 MiB"), std::string::npos);
  EXPECT_NE(ProblemOf([] { image::CheckImageBudget("a", 1LL << 40, 1LL << 40, 2); }).find("larger than the 64 Mpx"),
            std::string::npos);
  EXPECT_NE(ProblemOf([] { image::CheckImageBudget("a", 0, 5, 2); }).find("zero-size"), std::string::npos);
  EXPECT_THROW(image::Image(60000, 60000, image::PixelFormat::kUint16), OptionsError);
}

TEST_F(HostileLibrary, OutputSetDiscardRemovesOnlyWhatWasWrittenSince) {
  const std::string out = dir_ + "/out";
  Write("out/keep.txt", "another run's file");
  Write("out/replaced.csv", "old");
  Write("out/.partial/frame.json", "{}");
  const OutputSet outputs(out);
  WriteFileAtomic(out + "/replaced.csv", "new");
  WriteFileAtomic(out + "/new.json", "{}");
  fs::create_directories(out + "/analysis");
  WriteFileAtomic(out + "/analysis/a.csv", "x");
  WriteFileAtomic(out + "/.partial/frame2.json", "{}");
  Write("out/by_another_process.txt", "written meanwhile, not through this process's writer");
  EXPECT_EQ(outputs.Discard(), 3);
  EXPECT_TRUE(fs::exists(out + "/keep.txt"));
  EXPECT_TRUE(fs::exists(out + "/by_another_process.txt"));
  EXPECT_FALSE(fs::exists(out + "/replaced.csv"));
  EXPECT_FALSE(fs::exists(out + "/new.json"));
  EXPECT_FALSE(fs::exists(out + "/analysis"));
  EXPECT_TRUE(fs::exists(out + "/.partial/frame2.json"));  // the resume cache stays

  const std::string fresh = dir_ + "/fresh";
  const OutputSet created(fresh);
  fs::create_directories(fresh);
  WriteFileAtomic(fresh + "/calibration.json", "{}");
  EXPECT_EQ(created.Discard(), 1);
  EXPECT_FALSE(fs::exists(fresh));  // made by the command, empty again: removed
}

}  // namespace
}  // namespace starcal
