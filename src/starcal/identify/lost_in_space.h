#pragma once
// Lost-in-space star identification: no attitude prior. Detections + a nominal pinhole camera
// (principal point at the sensor centre, focal length in a range: nominal +-focal_tolerance or
// [focal_min_mm, focal_max_mm]) + one PatternDatabase or a ladder of them by scale band
// (pattern_bands.h) -> attitude cam_from_icrs, fitted focal length, parity and matched stars,
// accepted only when the false-match probability is below a threshold.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "starcal/core/parity.h"
#include "starcal/detect/detection.h"
#include "starcal/identify/pattern_database.h"

namespace starcal::identify {

using ::starcal::Parity;  // core/parity.h
using ::starcal::ParityName;

// What identification knows about the camera (no distortion model needed).
struct LisCamera {
  int width_px = 0;                 // sensor width (px)
  int height_px = 0;                // sensor height (px)
  double pixel_pitch_um = 0.0;      // pixel pitch (um)
  double focal_length_mm = 0.0;     // nominal focal length (mm); 0 with an explicit range
  double focal_tolerance = 0.10;    // relative: f is searched in nominal * (1 +- tolerance)
  double focal_min_mm = 0.0;        // with focal_max_mm > 0: the range searched (mm), used
  double focal_max_mm = 0.0;        //   instead of nominal +- tolerance
  Parity parity = Parity::kAuto;
  // True if usable; otherwise false with a one-line reason in *error.
  bool IsValid(std::string* error) const;
  // Focal lengths searched (mm): [focal_min_mm, focal_max_mm] when given, else
  // focal_length_mm * (1 -+ focal_tolerance).
  double MinFocalMm() const;
  double MaxFocalMm() const;
};

// Sets focal_min_mm/focal_max_mm of `camera` to cover a horizontal field of view range
// (degrees, full angle across width_px).
void SetFocalRangeFromHorizontalFov(double min_fov_deg, double max_fov_deg, LisCamera* camera);

// Tuning of the identifier.
struct LisOptions {
  int max_pattern_detections = 24;     // star-like detections (pattern_candidates.h) forming patterns
  double centroid_sigma_px = 0.5;      // assumed 1-sigma centroid error (px), sets tolerances
  double ratio_tolerance = 0.006;      // edge-ratio slack for model errors (f, distortion)
  double match_radius_fraction = 0.003;  // final match radius / image diagonal
  double min_match_radius_px = 2.0;    // lower bound of the final match radius (px)
  int verification_stars = 60;         // brightest predicted catalogue stars checked
  int min_matches = 8;                 // fewest matched stars accepted
  // Largest accepted RMS residual / final match radius. Coincidences spread uniformly within
  // the radius r give an RMS of r / sqrt(2) ~ 0.71 r; a true match gives the centroid noise.
  // Catches a wrong f and attitude that fit one corner of a wide field (issue 16 bench).
  double max_residual_fraction = 0.5;
  double max_false_match_probability = 1e-9;  // accept only below this (after multiplying by
                                              // the number of hypotheses tried)
  // Search budget, counted (not timed: the result does not depend on the machine's load or
  // the thread count). A lookup is one image pattern looked up at one trial scale.
  int max_lookups = 60000;             // give up after this many lookups
  int max_hypotheses = 3000;           // give up after this many verified hypotheses
  // Largest edge-ratio error (gnomonic, pinhole) tolerated from computing image patterns at a
  // trial focal length rather than the true one; sets the spacing of the trial scales.
  double scale_step_ratio_error = 0.006;
  // True if usable; otherwise false with a one-line reason in *error.
  bool IsValid(std::string* error) const;
};

enum class LisStatus {
  kIdentified,        // attitude found and verified
  kTooFewDetections,  // fewer than 4 usable detections
  kNoMatch,           // every pattern tried, none verified
  kBudgetExhausted,   // max_lookups or max_hypotheses reached before a verified match
};
const char* LisStatusName(LisStatus status);

// One identified star.
struct LisMatch {
  int detection_index = -1;      // index into the detections given
  uint32_t star_index = 0;       // index into PatternDatabase::stars()
  uint32_t catalog_index = 0;    // index into the catalogue list the database was built from
  uint32_t catalog_id = 0;       // catalogue id (HIP number)
  double residual_px = 0.0;      // |measured - predicted| with the fitted attitude and f (px)
};

struct LisResult {
  LisStatus status = LisStatus::kNoMatch;
  std::string reason;                    // one line; empty when identified
  Eigen::Quaterniond cam_from_icrs = Eigen::Quaterniond::Identity();  // v_cam = R v_icrs
  double focal_length_mm = 0.0;          // fitted pinhole focal length (mm)
  Parity parity = Parity::kNormal;       // parity used (never kAuto when identified)
  std::vector<LisMatch> matches;         // verified matches (pattern stars included)
  double false_match_probability = 1.0;  // chance that this many matches arise by accident
  double residual_rms_px = 0.0;          // RMS of the match residuals (px)
  double match_radius_px = 0.0;          // radius used for the final matching (px)
  int patterns_tried = 0;                // image patterns looked up
  int lookups = 0;                       // image pattern x trial scale lookups (the budget)
  int trial_scales = 0;                  // focal lengths image patterns are computed at
  int hypotheses_tried = 0;              // catalogue patterns verified
  double time_ms = 0.0;                  // wall time spent (ms), for reports only
  // IdentifyLostInSpaceNearFocal: identified within the prior's range (false: over the whole
  // range, or not identified).
  bool within_focal_prior = false;
  bool identified() const { return status == LisStatus::kIdentified; }
};

// Identifies the stars of one frame. Throws OptionsError on invalid camera or options; every
// other failure is reported in the result (status + reason), never as a wrong attitude.
LisResult IdentifyLostInSpace(const std::vector<detect::Detection>& detections,
                              const LisCamera& camera, const PatternDatabase& database,
                              const LisOptions& options = LisOptions());

// The same over several databases by scale band (ascending pattern_fov_deg, see
// pattern_bands.h): database k serves the focal lengths at which the sensor's short side spans
// between its pattern field and that of database k+1; every image pattern is looked up in the
// bands of all the trial scales before the next one (brightest patterns first, whatever the
// scale). One database serves the whole camera range.
LisResult IdentifyLostInSpace(const std::vector<detect::Detection>& detections,
                              const LisCamera& camera,
                              const std::vector<const PatternDatabase*>& databases,
                              const LisOptions& options = LisOptions());

// A frame of a series whose focal length earlier frames found (focal_prior_mm): searched first
// with the focal range narrowed to focal_prior_mm * (1 +- prior_tolerance) (within the camera's
// range), which needs a few trial scales instead of tens, and over the camera's whole range only
// when that finds nothing. Counters and time add up over both searches.
LisResult IdentifyLostInSpaceNearFocal(const std::vector<detect::Detection>& detections, const LisCamera& camera,
                                       const std::vector<const PatternDatabase*>& databases,
                                       const LisOptions& options, double focal_prior_mm,
                                       double prior_tolerance = 0.02);

}  // namespace starcal::identify
