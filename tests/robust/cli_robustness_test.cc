// The starcal binary under stress: determinism over thread counts and repeated runs, a run
// killed with SIGKILL and resumed, and a full disk. Small simulated series (tetra3 preset).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "cli_support.h"

namespace starcal::robust_testing {
namespace {

namespace fs = std::filesystem;

#define SKIP_WITHOUT_CATALOGUE()                                                   \
  if (!DefaultCatalogueInstalled()) GTEST_SKIP() << "Stellarium star files absent"; \
  if (!fs::exists(StarcalBinary())) GTEST_SKIP() << "starcal binary not built"

std::vector<std::string> RunArgs(const std::string& manifest, const std::string& out, int threads) {
  return {"run", manifest, "--out", out, "--threads", std::to_string(threads), "--quiet"};
}

bool HasTemporaries(const std::vector<std::string>& files) {
  for (const auto& f : files)
    if (f.find(".tmp.") != std::string::npos) return true;
  return false;
}

TEST(Determinism, RunGivesIdenticalOutputsFor1And2And4ThreadsAndRepeatedRuns) {
  SKIP_WITHOUT_CATALOGUE();
  const std::string dir = ScratchFolder("determinism");
  SimulateSmallSeries(dir + "/sim", 16, 60, {"--false", "0.1"});
  std::vector<std::string> outs;
  for (int threads : {1, 2, 4, 2}) {
    const std::string out = dir + "/out" + std::to_string(outs.size());
    fs::create_directories(out);
    std::string err;
    ASSERT_EQ(RunStarcal(RunArgs(dir + "/sim/manifest.json", out, threads), out, &err), 0) << err;
    outs.push_back(out);
  }
  const nlohmann::json reference = ComparableCalibration(outs[0] + "/calibration.json");
  ASSERT_TRUE(reference.contains("camera") || reference.size() > 3);
  for (size_t k = 1; k < outs.size(); ++k) {
    SCOPED_TRACE(outs[k]);
    // Every digit written: the JSON text without provenance and timing, frames.csv (without its
    // identification time), stars.csv.
    EXPECT_EQ(ComparableCalibration(outs[k] + "/calibration.json").dump(1), reference.dump(1));
    EXPECT_EQ(ComparableFramesCsv(outs[k] + "/frames.csv"), ComparableFramesCsv(outs[0] + "/frames.csv"));
    EXPECT_EQ(Slurp(outs[k] + "/stars.csv"), Slurp(outs[0] + "/stars.csv"));
  }
  // The simulation's seed is recorded in its truth.
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir + "/sim/truth.json")).at("seed").get<int>(), 11);
}

TEST(Resumption, KilledRunLeavesNoPartialFileAndResumesToTheUninterruptedResult) {
  SKIP_WITHOUT_CATALOGUE();
  const std::string dir = ScratchFolder("resume");
  SimulateSmallSeries(dir + "/sim", 96, 120);
  const std::string manifest = dir + "/sim/manifest.json";
  const std::string clean = dir + "/clean", killed = dir + "/killed";
  fs::create_directories(clean);
  fs::create_directories(killed);
  std::string err;
  ASSERT_EQ(RunStarcal(RunArgs(manifest, clean, 1), clean, &err), 0) << err;
  // Kill as soon as the first batch of identified frames is cached.
  const Child child = StartStarcal(RunArgs(manifest, killed, 1), killed);
  int cached = 0;
  for (int waited_ms = 0; waited_ms < 60000; ++waited_ms) {
    cached = 0;
    std::error_code ec;
    if (fs::exists(killed + "/.partial", ec))
      for (const auto& e : fs::directory_iterator(killed + "/.partial", ec))
        if (e.path().extension() == ".json") ++cached;
    if (cached > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  kill(child.pid, SIGKILL);
  ASSERT_EQ(Wait(child), 128 + SIGKILL) << "the run ended before it could be killed";
  ASSERT_GT(cached, 0);
  // No output under its final name yet, and every cache entry complete JSON.
  for (const auto& f : ListFiles(killed)) {
    if (f.rfind(".partial/", 0) == 0 && f.find(".tmp.") == std::string::npos && f != ".partial/key") {
      EXPECT_NO_THROW(nlohmann::json::parse(Slurp(killed + "/" + f))) << f;
    }
    EXPECT_TRUE(f == "stdout.txt" || f == "stderr.txt" || f.rfind(".partial/", 0) == 0) << f;
  }
  // Resume: reuses the cache, then removes it; outputs equal the uninterrupted run's.
  ASSERT_EQ(RunStarcal(RunArgs(manifest, killed, 1), killed, &err), 0) << err;
  const auto files = ListFiles(killed);
  EXPECT_FALSE(HasTemporaries(files));
  EXPECT_FALSE(fs::exists(killed + "/.partial"));
  EXPECT_EQ(ComparableCalibration(killed + "/calibration.json").dump(1),
            ComparableCalibration(clean + "/calibration.json").dump(1));
  EXPECT_EQ(ComparableFramesCsv(killed + "/frames.csv"), ComparableFramesCsv(clean + "/frames.csv"));
  EXPECT_EQ(Slurp(killed + "/stars.csv"), Slurp(clean + "/stars.csv"));
}

TEST(AtomicOutputs, FullDiskGivesAClearErrorAndNoPartialFile) {
  SKIP_WITHOUT_CATALOGUE();
  const std::string dir = ScratchFolder("fulldisk");
  SimulateSmallSeries(dir + "/sim", 16, 60);
  const std::string logs = dir + "/logs";
  fs::create_directories(logs);
  const std::string mount_point = dir + "/disk";
  fs::create_directories(mount_point);
  // A 32 KiB tmpfs when we may mount (root); otherwise a 32 KiB file-size limit (EFBIG).
  const bool mounted = geteuid() == 0 && mount("tmpfs", mount_point.c_str(), "tmpfs", 0, "size=32k") == 0;
  const std::string out = mount_point + "/out";
  Child child = StartStarcal(RunArgs(dir + "/sim/manifest.json", out, 2), logs, mounted ? 0 : 32 * 1024);
  const int code = Wait(child);
  const std::string err = Slurp(child.stderr_path);
  const auto files = ListFiles(out);
  // Whatever made it to the disk under a final name is complete (read before unmounting).
  std::vector<std::string> incomplete;
  for (const auto& f : files) {
    if (f.size() > 5 && f.substr(f.size() - 5) == ".json") {
      try {
        const nlohmann::json parsed = nlohmann::json::parse(Slurp(out + "/" + f));
        EXPECT_TRUE(parsed.is_object() || parsed.is_array()) << f;
      } catch (const std::exception&) {
        incomplete.push_back(f);
      }
    }
  }
  if (mounted) umount(mount_point.c_str());
  EXPECT_TRUE(incomplete.empty()) << incomplete.front();
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find(mounted ? "No space left on device" : "File too large"), std::string::npos) << err;
  EXPECT_NE(err.find(out), std::string::npos) << "the error names the file: " << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(HasTemporaries(files));
  std::printf("full disk (%s): %zu complete files, error: %s", mounted ? "32 KiB tmpfs" : "RLIMIT_FSIZE",
              files.size(), err.c_str());
}

// `plan --design`: the whole command as a user runs it (space camera, no frames), and the options
// that cannot apply refused before any work, with nothing written.
TEST(PlanDesign, ProposesASeriesAndRefusesOptionsThatCannotApply) {
  SKIP_WITHOUT_CATALOGUE();
  const std::string dir = ScratchFolder("design");
  const std::string manifest = dir + "/design.json";
  {
    std::ofstream f(manifest);
    f << R"({"camera": {"width_px": 1024, "height_px": 768, "pixel_pitch_um": 6.9, "focal_length_mm": 35.0},
             "catalog": {"path": ")" << STARCAL_DEFAULT_STELLARIUM_DIR << R"(", "max_magnitude": 8.0}})";
  }
  std::string err;
  const std::string out = dir + "/out";
  ASSERT_EQ(RunStarcal({"plan", manifest, "--design", "--start-utc", "2016-07-02T21:00:00Z", "--out", out, "--quiet"},
                       dir, &err), 0) << err;
  const auto files = ListFiles(out);
  EXPECT_EQ(files, (std::vector<std::string>{"design.json", "plan.html", "plan.json", "planned_manifest.json"}));
  const nlohmann::json design = nlohmann::json::parse(Slurp(out + "/design.json"));
  EXPECT_TRUE(design["recommended"]["mode"] == "rotation" || design["recommended"]["mode"] == "static");
  // The proposed manifest is a planned manifest `plan` reads.
  ASSERT_EQ(RunStarcal({"plan", out + "/planned_manifest.json", "--out", dir + "/replan", "--quiet", "--no-html"}, dir, &err), 0)
      << err;
  // Refused before any work, exit 2, nothing written.
  EXPECT_EQ(RunStarcal({"plan", manifest, "--design", "--out", dir + "/o2"}, dir, &err), 2);
  EXPECT_NE(err.find("--start-utc"), std::string::npos) << err;
  EXPECT_EQ(RunStarcal({"plan", out + "/planned_manifest.json", "--start-utc", "2016-07-02T21:00:00Z", "--out",
                        dir + "/o3"}, dir, &err), 2);
  EXPECT_NE(err.find("only with --design"), std::string::npos) << err;
  // A design manifest gives no frames.
  EXPECT_EQ(RunStarcal({"plan", out + "/planned_manifest.json", "--design", "--start-utc", "2016-07-02T21:00:00Z",
                        "--out", dir + "/o4"}, dir, &err), 1);
  EXPECT_NE(err.find("frames"), std::string::npos) << err;
  for (const char* o : {"/o2", "/o3", "/o4"}) EXPECT_FALSE(fs::exists(dir + o)) << o;
}

}  // namespace
}  // namespace starcal::robust_testing
