// libFuzzer target for the files of the joint fit over shards (calibrate/shards_json.h, what
// `starcal shard-reduce --camera` and `shard-step` read): the first byte chooses a camera (even)
// or a reduction (odd), the rest is the JSON text. Every failure must be a starcal::Error with a
// message; a camera that reads has finite parameters with f > 0; a reduction that reads has a
// P x P information and a P gradient, all finite, and its step (StepShardCamera at a camera of
// that size) is refused with an Error or gives finite parameters.
#include <cstdint>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/shards_json.h"
#include "starcal/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  if (size < 1) return 0;
  const bool camera = data[0] % 2 == 0;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(std::string(reinterpret_cast<const char*>(data + 1), size - 1));
  } catch (const nlohmann::json::exception&) {
    return 0;  // not JSON: ReadJsonFile's error, not this reader's
  }
  try {
    if (camera) {
      const calibrate::ShardCamera c = calibrate::ShardCameraFromJson(j, "camera.json");
      if (c.parameters.size() < 3 || !c.parameters.allFinite() || !(c.parameters[2] > 0)) std::abort();
      return 0;
    }
    const calibrate::ShardReduction r = calibrate::ShardReductionFromJson(j, "reduction.json");
    const Eigen::Index p = r.gradient.size();
    if (r.information.rows() != p || r.information.cols() != p || !r.information.allFinite() ||
        !r.gradient.allFinite())
      std::abort();
    if (p < 3) return 0;
    calibrate::ShardCamera at;
    at.distortion_degree = r.distortion_degree;
    at.parameters = Eigen::VectorXd::Zero(p);
    at.parameters[2] = 1.0;
    try {
      const calibrate::ShardCamera next = calibrate::StepShardCamera(at, r);
      if (!next.parameters.allFinite()) std::abort();
      (void)calibrate::ShardCovariance(r);
    } catch (const Error& e) {
      if (e.what()[0] == '\0') std::abort();
    }
  } catch (const Error& e) {
    if (e.what()[0] == '\0') std::abort();
  }
  return 0;
}
