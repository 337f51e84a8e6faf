#include "starcal/pipeline/parity.h"

#include <algorithm>

#include <fmt/format.h>

#include "starcal/core/error.h"

namespace starcal::pipeline {

std::string ParityResolution::Describe() const {
  if (!from_frames) return fmt::format("parity {} (given by the manifest)", ParityName(parity));
  const int agreeing = parity == Parity::kFlipped ? frames_flipped : frames_normal;
  std::string text = fmt::format("parity {} (auto: {} of {} identified frames)", ParityName(parity), agreeing,
                                 frames_normal + frames_flipped);
  if (frames_rejected > 0) text += fmt::format("; {} frame(s) of the other parity rejected", frames_rejected);
  return text;
}

ParityResolution ResolveParity(const series::Manifest& manifest, std::vector<calibrate::FrameReport>* reports) {
  ParityResolution out;
  std::string normal_ids, flipped_ids;
  for (const auto& r : *reports) {
    if (r.status != calibrate::FrameStatus::kOk) continue;
    std::string& ids = r.parity == Parity::kFlipped ? flipped_ids : normal_ids;
    (r.parity == Parity::kFlipped ? out.frames_flipped : out.frames_normal) += 1;
    ids += (ids.empty() ? "" : ", ") + r.frame_id;
  }
  if (manifest.camera.parity != Parity::kAuto) {
    out.parity = manifest.camera.parity;
    const int other = out.parity == Parity::kFlipped ? out.frames_normal : out.frames_flipped;
    if (other > 0)
      throw InputError(manifest.path, fmt::format("camera.parity is {} but frames were identified with the other "
                                                  "parity ({})", ParityName(out.parity),
                                                  out.parity == Parity::kFlipped ? normal_ids : flipped_ids));
    return out;
  }
  out.from_frames = true;
  if (out.frames_normal > 0 && out.frames_normal == out.frames_flipped)
    throw InputError(manifest.path, fmt::format("camera.parity auto: the identified frames disagree evenly, {} normal "
                                                "({}) and {} flipped ({}); set camera.parity",
                                                out.frames_normal, normal_ids, out.frames_flipped, flipped_ids));
  out.parity = out.frames_flipped > out.frames_normal ? Parity::kFlipped : Parity::kNormal;
  const int agreeing = std::max(out.frames_normal, out.frames_flipped);
  for (auto& r : *reports) {
    if (r.status != calibrate::FrameStatus::kOk || r.parity == out.parity) continue;
    r.status = calibrate::FrameStatus::kRejected;
    r.reason = fmt::format("identified with parity {}, but {} other frame(s) with parity {}: a series is one camera "
                           "readout (camera.parity auto)", ParityName(r.parity), agreeing, ParityName(out.parity));
    ++out.frames_rejected;
  }
  return out;
}

camera::SensorGeometry SensorOf(const series::Manifest& m, Parity parity) {
  if (parity == Parity::kAuto) throw OptionsError("a sensor's parity must be resolved (normal or flipped), not auto");
  return camera::SensorGeometry{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um, parity};
}

}  // namespace starcal::pipeline
