#pragma once
// The readout parity a run calibrates with (SPEC section 3, camera.parity): the manifest's
// `normal` or `flipped` as given, or for `auto` the parity lost-in-space found on the
// identified frames, which must agree.
#include <string>
#include <vector>

#include "starcal/calibrate/calibration_io.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

// The parity used and where it came from.
struct ParityResolution {
  Parity parity = Parity::kNormal;  // normal or flipped, never auto
  bool from_frames = false;         // the manifest said auto: found on the frames
  int frames_normal = 0;            // identified frames of each parity (before resolution)
  int frames_flipped = 0;
  int frames_rejected = 0;          // frames of the minority parity, now status "rejected"
  // One line for the console, e.g. "parity flipped (auto: 8 of 8 identified frames)".
  std::string Describe() const;
};

// Resolves the parity of a run from the identified frames (status "ok"). For `auto`, frames of
// the minority parity are marked "rejected" with the reason (a mixed series is not one camera
// readout); an even split throws InputError naming the manifest, as does a frame identified
// with a parity other than the manifest's normal/flipped (a defect, never expected).
ParityResolution ResolveParity(const series::Manifest& manifest, std::vector<calibrate::FrameReport>* reports);

// The manifest's sensor (size, pitch) with a resolved parity.
camera::SensorGeometry SensorOf(const series::Manifest& manifest, Parity parity);

}  // namespace starcal::pipeline
