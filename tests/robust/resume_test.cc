// pipeline/resume.h: exact round trip of cached identification results, cache keys, stale
// temporaries of killed writers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/pipeline/resume.h"

namespace starcal::pipeline {
namespace {

namespace fs = std::filesystem;

std::string Scratch(const std::string& name) {
  const std::string dir = (fs::temp_directory_path() / ("starcal_resume_" + std::to_string(getpid()) + name)).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

calibrate::FrameReport SampleReport() {
  calibrate::FrameReport r;
  r.frame_id = "s01-0007";
  r.series = "s01";
  r.time_utc = "2016-07-02T21:00:56.000Z";
  r.exposure_ms = 1000;
  r.temperatures_c = {{"T2", 19.123456789012345}, {"T4", 20.1}};
  r.stars_detected = 2;
  r.identification_rms_um = NAN;
  r.identification.ok = true;
  r.identification.cam_from_icrs = Eigen::Quaterniond(0.1, 0.2, 0.3, 0.9).normalized();
  r.identification.focal_length_mm = 125.00012345678901;
  r.identification.residual_rms_px = 1.0 / 3.0;
  r.identification.stars_detected = 2;
  identify::StarObservation s;
  s.detection_index = 1;
  s.measured_px = {1234.5678901234567, 0.1 + 0.2};
  s.sigma_px = 0.046875;
  s.flux = 1e5 / 7;
  s.catalog_index = 4321;
  s.catalog_id = 91262;
  s.direction_icrs = Eigen::Vector3d(0.1, -0.7, 0.3).normalized();
  s.v_mag = 0.03f;
  s.b_v = NAN;
  s.spectral_class = 'A';
  r.identification.stars = {s, s};
  r.identification.stars[1].spectral_class = '?';
  r.identification.stars[1].b_v = -0.001f;
  return r;
}

TEST(Resume, FrameReportRoundTripIsExactIncludingNaN) {
  const calibrate::FrameReport a = SampleReport();
  const nlohmann::json j = nlohmann::json::parse(FrameReportToJson(a).dump());
  const calibrate::FrameReport b = FrameReportFromJson(j, "test");
  EXPECT_EQ(b.frame_id, a.frame_id);
  EXPECT_EQ(b.temperatures_c, a.temperatures_c);
  EXPECT_TRUE(std::isnan(b.identification_rms_um));
  EXPECT_EQ(b.identification.cam_from_icrs.coeffs(), a.identification.cam_from_icrs.coeffs());
  EXPECT_EQ(b.identification.focal_length_mm, a.identification.focal_length_mm);
  EXPECT_EQ(b.identification.residual_rms_px, a.identification.residual_rms_px);
  ASSERT_EQ(b.identification.stars.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const auto &x = a.identification.stars[k], &y = b.identification.stars[k];
    EXPECT_EQ(y.measured_px, x.measured_px);
    EXPECT_EQ(y.direction_icrs, x.direction_icrs);
    EXPECT_EQ(y.flux, x.flux);
    EXPECT_EQ(y.sigma_px, x.sigma_px);
    EXPECT_EQ(y.catalog_id, x.catalog_id);
    EXPECT_EQ(y.v_mag, x.v_mag);
    EXPECT_EQ(std::isnan(y.b_v), std::isnan(x.b_v));
    if (!std::isnan(x.b_v)) {
      EXPECT_EQ(y.b_v, x.b_v);
    }
    EXPECT_EQ(y.spectral_class, x.spectral_class);
  }
  EXPECT_THROW(FrameReportFromJson(nlohmann::json::object(), "bad.json"), InputError);
}

// Regression (fuzz_resume_cache, after 29 min): a cached count such as "stars_detected": 2e19
// was cast to int by nlohmann's get<int>() (UBSan: outside the range of int). Every cached
// integer must now be a JSON integer in its type's range, else InputError naming the key.
TEST(Resume, CachedIntegersOutOfRangeOrNotIntegersAreInputErrors) {
  const nlohmann::json good = FrameReportToJson(SampleReport());
  const auto message = [](const nlohmann::json& j) {
    try {
      FrameReportFromJson(j, "cache.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  nlohmann::json j = good;
  j["stars_detected"] = 2e19;
  EXPECT_EQ(message(j), "cache.json: bad cached frame: stars_detected 2e+19 is not an integer in range");
  j = good;
  j["identification"]["stars_detected"] = 3000000000u;
  EXPECT_NE(message(j).find("identification.stars_detected 3000000000 is not an integer"), std::string::npos);
  j = good;
  j["identification"]["stars"][0][0] = 1.5;  // detection_index
  EXPECT_NE(message(j).find("detection_index 1.5 is not an integer"), std::string::npos);
  j = good;
  j["identification"]["stars"][1][5] = -1;  // catalog_index
  EXPECT_NE(message(j).find("catalog_index -1 is not an integer"), std::string::npos);
  j = good;
  j["identification"]["stars"][1][6] = 4294967296u;  // catalog_id, 2^32
  EXPECT_NE(message(j).find("catalog_id 4294967296 is not an integer"), std::string::npos);
  j = good;
  j["identification"]["stars"][1][6] = 4294967295u;  // the largest uint32 reads
  EXPECT_EQ(FrameReportFromJson(j, "cache.json").identification.stars[1].catalog_id, 4294967295u);
}

TEST(Resume, CacheIsReusedOnlyForTheSameManifestOptionsAndInput) {
  const std::string dir = Scratch("cache");
  WriteFileAtomic(dir + "/manifest.json", "{\"frames\": []}\n");
  WriteFileAtomic(dir + "/f7.csv", "x_px,y_px,flux\n1,2,3\n");
  series::FrameSpec frame;
  frame.id = "s01-0007";
  frame.detections_path = dir + "/f7.csv";
  const nlohmann::json options = {{"method", "joint"}};
  const ResumeCache cache = OpenResumeCache(dir + "/out", dir + "/manifest.json", options);
  EXPECT_FALSE(LoadCachedFrame(cache, frame).has_value());
  StoreCachedFrame(cache, frame, SampleReport());
  ASSERT_TRUE(LoadCachedFrame(cache, frame).has_value());
  EXPECT_EQ(LoadCachedFrame(cache, frame)->identification.focal_length_mm, 125.00012345678901);
  // Same manifest and options: still there. Other options: cleared.
  EXPECT_TRUE(LoadCachedFrame(OpenResumeCache(dir + "/out", dir + "/manifest.json", options), frame));
  const ResumeCache other = OpenResumeCache(dir + "/out", dir + "/manifest.json", {{"method", "stepwise"}});
  EXPECT_NE(other.key, cache.key);
  EXPECT_FALSE(LoadCachedFrame(other, frame).has_value());
  // A changed input file invalidates its frame.
  StoreCachedFrame(other, frame, SampleReport());
  WriteFileAtomic(dir + "/f7.csv", "x_px,y_px,flux\n1,2,4\n");
  EXPECT_FALSE(LoadCachedFrame(other, frame).has_value());
  RemoveResumeCache(other);
  EXPECT_FALSE(fs::exists(dir + "/out/.partial"));
  fs::remove_all(dir);
}

TEST(Resume, StaleTemporariesOfDeadWritersAreRemoved) {
  const std::string dir = Scratch("stale");
  // pid 1 is alive (init); a pid above the kernel maximum (4194304) never runs.
  WriteFileAtomic(dir + "/stars.csv.tmp.9999999", "half");
  WriteFileAtomic(dir + "/frames.csv.tmp." + std::to_string(getpid()), "being written");
  WriteFileAtomic(dir + "/calibration.json", "{}");
  EXPECT_EQ(RemoveStaleTemporaries(dir), 1);
  EXPECT_FALSE(fs::exists(dir + "/stars.csv.tmp.9999999"));
  EXPECT_TRUE(fs::exists(dir + "/frames.csv.tmp." + std::to_string(getpid())));
  EXPECT_TRUE(fs::exists(dir + "/calibration.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace starcal::pipeline
