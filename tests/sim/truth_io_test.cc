// sim::ReadTruth (truth.json of `starcal simulate`, read by `run --truth` / `analyse --truth`)
// on hand-written files: what it reads, and one-line errors naming the file for attitudes that
// are not 4 numbers of a unit quaternion.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/sim/simulator.h"

namespace starcal::sim {
namespace {

// truth.json with one frame whose cam_from_icrs is `q`.
std::string WriteTruth(const std::string& name, const nlohmann::json& q) {
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/tests/sim/truth_io";
  std::filesystem::create_directories(dir);
  nlohmann::json truth;
  truth["camera"] = camera::ToJson(camera::CameraModel::Pinhole({640, 480, 5.0}, 25.0, {0.0, 0.0}));
  truth["focal_slope_um_per_c"] = 1.5;
  truth["frames"] = {{{"id", "f000"}, {"cam_from_icrs", {1.0, 0.0, 0.0, 0.0}}, {"focal_length_mm", 25.0}},
                     {{"id", "f001"}, {"cam_from_icrs", q}, {"focal_length_mm", 25.001}}};
  WriteFileAtomic(dir + "/" + name, truth.dump());
  return dir + "/" + name;
}

TEST(TruthIo, ReadsFramesAttitudesAndFocalLengths) {
  const Truth t = ReadTruth(WriteTruth("good.json", {0.6, 0.0, 0.8, 0.0}));
  ASSERT_EQ(t.frame_ids.size(), 2u);
  EXPECT_EQ(t.frame_ids[1], "f001");
  EXPECT_DOUBLE_EQ(t.cam_from_icrs[1].w(), 0.6);
  EXPECT_DOUBLE_EQ(t.cam_from_icrs[1].y(), 0.8);
  EXPECT_DOUBLE_EQ(t.focal_length_mm[1], 25.001);
  EXPECT_DOUBLE_EQ(t.focal_slope_um_per_c, 1.5);
  EXPECT_DOUBLE_EQ(t.temperature_reference_c, 20.0);  // default
}

// fuzz_truth's finding: a cam_from_icrs of fewer than 4 numbers was read past the end of the
// JSON array (ASan heap-buffer-overflow); more than 4 or a non-unit one was taken as it was.
TEST(TruthIo, AttitudeThatIsNotFourNumbersOfAUnitQuaternionIsAnInputError) {
  const std::vector<std::pair<std::string, nlohmann::json>> bad = {
      {"three.json", {1.0, 0.0, 0.0}},
      {"five.json", {1.0, 0.0, 0.0, 0.0, 0.0}},
      {"object.json", {{"w", 1.0}}},
      {"scaled.json", {2.0, 0.0, 0.0, 0.0}},
      {"text.json", {"1", 0.0, 0.0, 0.0}}};
  for (const auto& [name, q] : bad) {
    const std::string path = WriteTruth(name, q);
    try {
      ReadTruth(path);
      ADD_FAILURE() << name;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path) << name;
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << name;
    }
  }
  try {
    ReadTruth(WriteTruth("three_again.json", {1.0, 0.0, 0.0}));
  } catch (const InputError& e) {
    EXPECT_EQ(e.problem(), "frames[1].cam_from_icrs must be an array of 4 numbers (qw, qx, qy, qz)");
  }
}

}  // namespace
}  // namespace starcal::sim
