#pragma once
// Guided identification: given an approximate attitude (within ~2 deg, roll included) and a
// focal length within ~10%, find which detections are which catalogue stars, and refine the
// attitude and focal length.
//
// Method: (1) coarse search by voting: for a grid of focal-length scales and roll offsets, the
// brightest detections and the brightest predicted stars vote for an image translation; the
// peak of the 2-D vote histogram gives the coarse transform. (2) Iterative matching: project
// all candidates with the current attitude and f, take mutual nearest neighbours within a
// tolerance that shrinks (50 -> 3 px and then 5 x the residual RMS), and refit attitude and f
// by Gauss-Newton on the tangent-plane residuals of SPEC eq. (1). A match is also rejected
// when another candidate is almost as close (ambiguous).
#include <string>
#include <vector>

#include "starcal/camera/camera_model.h"
#include "starcal/detect/detection.h"
#include "starcal/identify/observations.h"

namespace starcal::identify {

struct GuidedMatchOptions {
  double max_pointing_error_deg = 2.5;   // how far off the hint may be (boresight and roll)
  double max_focal_error = 0.12;         // relative focal-length error to search
  int bright_detections = 40;            // detections used in the coarse vote
  int bright_candidates = 80;            // predicted stars used in the coarse vote
  double final_tolerance_px = 3.0;       // largest final match distance (px)
  double ambiguity_ratio = 2.0;          // second-nearest must be this much farther
  int min_matches = 8;                   // fewer: the frame is not identified
  bool fit_focal_length = true;          // refine f (else keep the camera's)
  bool IsValid(std::string* error) const;
};

// Matches detections to candidates (catalogue stars with apparent directions) near the
// attitude `cam_from_icrs_hint`, using `camera` for projection (its focal length is the
// nominal start). Never throws on bad data: a failure is reported in the result.
IdentifiedFrame GuidedMatch(const std::vector<detect::Detection>& detections,
                            const std::vector<CandidateStar>& candidates,
                            const camera::CameraModel& camera,
                            const Eigen::Quaterniond& cam_from_icrs_hint,
                            const GuidedMatchOptions& options);

// Refits attitude (and optionally f) to fixed matches, unweighted, by SolveAttitude
// (attitude_solver.h) on the tangent-plane residuals (8 iterations at the most). Returns the RMS
// residual per star (px, both axes). Used by GuidedMatch and by attitude-only verification.
double RefineAttitude(const std::vector<Eigen::Vector2d>& measured_px,
                      const std::vector<Eigen::Vector3d>& directions_icrs,
                      const camera::CameraModel& camera, bool fit_focal_length,
                      Eigen::Quaterniond* cam_from_icrs, double* focal_length_mm);

}  // namespace starcal::identify
