#pragma once
// Campaign design (`starcal plan --design`, docs/planning.md): from a camera, a site (or space)
// and a time window, propose the series to shoot. The paper's two shooting modes are compared:
//   - rotation: the camera on a platform turning about its boresight by a fixed step per frame,
//     the field fixed on the sky (stars sweep circles about the principal point);
//   - static: the camera fixed to the ground (or inertial in space), the sky drifting through
//     the field with the Earth's rotation (stars sweep lines, or circles near the pole).
// Every candidate (sky field, step or frame interval) is judged by the plan of issue 19 itself
// (PredictFrames, the cumulative K_f and points, PredictAccuracy: the inverse Fisher information
// of the real joint fit): the frames needed to reach the K_f and points targets, and the
// predicted accuracy there.
#include <optional>
#include <string>
#include <vector>

#include "starcal/plan/plan.h"
#include "starcal/series/manifest.h"
#include "starcal/sim/simulator.h"

namespace starcal::plan {

// What to design and how candidates are judged.
struct DesignOptions {
  PlanOptions plan;                           // stars per frame, centroid sigma, degree, targets
  std::string start_utc;                      // start of the observing window (ISO 8601 UTC), required
  double window_hours = 2.0;                  // length of the observing window (h)
  double rotation_interval_s = 8.0;           // time between frames on the rotation platform (s)
  // Rotation steps tried (deg per frame); each candidate series is one full turn at most.
  std::vector<double> rotation_steps_deg = {5, 10, 15, 20, 30, 45, 60, 90};
  // Frame intervals tried in static mode (s); frames fill the window, at most max_frames.
  std::vector<double> static_intervals_s = {8, 30, 60, 120, 300, 600};
  int max_frames = 360;                       // longest candidate series
  // Ground: fields tried at these elevations (deg) and every azimuth_step_deg of azimuth.
  std::vector<double> elevations_deg = {40, 55, 70, 85};
  double azimuth_step_deg = 45;
  // Space: fields tried on a grid of declinations (deg) and every ra_step_deg of RA.
  std::vector<double> declinations_deg = {-75, -45, -15, 15, 45, 75};
  double ra_step_deg = 45;
  bool IsValid(std::string* error) const;
};

// One sky field tried: where the camera would point at the window's start and the stars it sees.
struct FieldCandidate {
  double azimuth_deg = 0, elevation_deg = 0;  // ground (site given)
  double ra_deg = 0, dec_deg = 0;             // boresight at the window's start (ICRS)
  int stars = 0;                              // catalogue stars on the sensor (to max_magnitude)
};

// The shooting modes of the paper.
enum class ShootingModeChoice { kRotation, kStatic };
const char* ShootingModeName(ShootingModeChoice mode);

// One candidate series and what the plan predicts for it.
struct SeriesCandidate {
  ShootingModeChoice mode = ShootingModeChoice::kRotation;
  double rotation_step_deg = 0;               // rotation mode
  double frame_interval_s = 0;                // time between frames (s)
  int frames = 0;                             // frames of the candidate (before cutting at the targets)
  int frames_needed = -1;                     // first N frames reaching K_f and points; -1: never
  double duration_s = 0;                      // time to shoot the frames needed (or all)
  double field_fill = 0;                      // cumulative K_f of the frames needed (or all)
  PredictedAccuracy predicted;                // calibrating with the frames needed (or all)
};

// A whole design.
struct Design {
  std::vector<FieldCandidate> fields;         // every field tried, best first
  FieldCandidate field;                       // the chosen one
  std::vector<SeriesCandidate> candidates;    // every series tried
  int best_rotation = -1, best_static = -1;   // indices into candidates (-1: none determined)
  ShootingModeChoice recommended_mode = ShootingModeChoice::kRotation;
  std::string reason;                         // why that mode, in one sentence
  series::Manifest manifest;                  // the recommended series as a planned manifest
};

// The simulator's description of a candidate series in the manifest's camera and site (pinhole,
// no distortion: only the pointings matter), pointing at `field`.
sim::SimulationOptions CandidateSeries(const series::Manifest& manifest, const FieldCandidate& field,
                                       const DesignOptions& options, ShootingModeChoice mode, double step_or_interval,
                                       int frames);

// The planned manifest of a candidate series: manifest's camera, site and catalogue, frames with
// pointing_hint (RA, Dec, roll), time, platform angle.
series::Manifest PlannedManifest(const series::Manifest& manifest, const sim::SimulationOptions& series);

// Designs the campaign. `manifest` gives the camera (with focal length), site and catalogue; its
// frames are ignored (read with FrameData::kDesign: none). Throws OptionsError / InputError.
Design MakeDesign(const series::Manifest& manifest, const catalog::Catalog& catalog, const DesignOptions& options);

}  // namespace starcal::plan
