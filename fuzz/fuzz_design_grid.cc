// libFuzzer target for the design-grid CSV (x_px,y_px,dx_um,dy_um; `run --design-grid`,
// `analyse --design-grid`): analysis::ReadDesignGrid without and with the sensor's bounds, then
// CompareWithDesign against a fixed polynomial camera, as the analysis does. Every failure must
// be a starcal::Error; a comparison that succeeds has finite statistics.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_cameras.h"
#include "fuzz_support.h"
#include "starcal/analysis/distortion_maps.h"
#include "starcal/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  static const std::string path = fuzz::ScratchPath(".design.csv");
  if (!fuzz::WriteInput(path, data, size)) return 0;
  static const camera::CameraModel camera = fuzz::PolynomialCamera();  // the seeds' sensor
  try {
    analysis::ReadDesignGrid(path);
    analysis::ReadDesignGrid(path, &camera.sensor);
    const analysis::DesignComparison dc = analysis::CompareWithDesign(camera, path);
    if (!std::isfinite(dc.rms_um) || !std::isfinite(dc.mean_um) || !std::isfinite(dc.max_um) ||
        !dc.gauge_removed_um.allFinite())
      std::abort();
  } catch (const Error& e) {
    if (e.what()[0] == '\0') std::abort();
  }
  return 0;
}
