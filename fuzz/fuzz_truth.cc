// libFuzzer target for truth.json (sim::ReadTruth, what `run --truth` and `analyse --truth`
// read): bytes -> scratch file -> Truth. Every failure must be a starcal::Error; a truth that
// reads has one attitude and one focal length per frame and a camera that maps its sensor
// centre to a unit direction.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.h"
#include "starcal/core/error.h"
#include "starcal/sim/simulator.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  static const std::string path = fuzz::ScratchPath(".truth.json");
  if (!fuzz::WriteInput(path, data, size)) return 0;
  try {
    const sim::Truth truth = sim::ReadTruth(path);
    if (truth.cam_from_icrs.size() != truth.frame_ids.size() || truth.focal_length_mm.size() != truth.frame_ids.size())
      std::abort();
    const camera::SensorGeometry& s = truth.camera.sensor;
    try {
      const Eigen::Vector3d d = truth.camera.DirectionFromPixel({0.5 * s.width_px, 0.5 * s.height_px});
      if (!d.allFinite() || std::abs(d.norm() - 1.0) > 1e-9) std::abort();
    } catch (const Error&) {
    }
  } catch (const Error& e) {
    if (e.what()[0] == '\0') std::abort();
  }
  return 0;
}
