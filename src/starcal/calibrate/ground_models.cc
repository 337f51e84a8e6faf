#include "starcal/calibrate/ground_models.h"

namespace starcal::calibrate {

void ApplyGroundModels(const GroundModels& models, CalibrationFrame* frame) {
  for (auto& star : frame->stars) {
    star.direction_icrs = models.refraction.Apply(star.direction_icrs);
    star.measured_px = models.pixel_phase.CorrectPx(star.measured_px);
  }
}

}  // namespace starcal::calibrate
