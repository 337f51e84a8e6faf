// libFuzzer target for the design-grid CSV (x_px,y_px,dx_um,dy_um; `run --design-grid`,
// `analyse --design-grid`): analysis::ReadDesignGrid without and with the sensor's bounds, then
// CompareWithDesign against a fixed polynomial camera, as the analysis does. Every failure must
// be a starcal::Error; a comparison that succeeds has finite statistics.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.h"
#include "starcal/analysis/distortion_maps.h"
#include "starcal/camera/camera_model.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"

namespace {

// A 640 x 480 px, 5 um camera with a few um of degree-3 distortion (the seeds' sensor).
const starcal::camera::CameraModel& FuzzCamera() {
  static const starcal::camera::CameraModel camera = [] {
    using starcal::camera::PolynomialDistortion;
    const int n = PolynomialDistortion::NumTerms(3);
    Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * n);
    for (int k = 3; k < n; ++k) {
      c[k] = 1.5 * std::sin(1.0 + k);
      c[n + k] = -1.1 * std::cos(0.5 + k);
    }
    return starcal::camera::CameraModel::Polynomial({640, 480, 5.0}, 25.0, {0.01, -0.02}, 3, c);
  }();
  return camera;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  static const std::string path = fuzz::ScratchPath(".design.csv");
  if (!fuzz::WriteInput(path, data, size)) return 0;
  const camera::CameraModel& camera = FuzzCamera();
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
