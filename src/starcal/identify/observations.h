#pragma once
// Identified stars of a frame: what identification hands to calibration.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace starcal::identify {

// A catalogue star predicted on a frame: its apparent direction at the frame time.
struct CandidateStar {
  uint32_t catalog_index = 0;         // index into Catalog::stars()
  uint32_t catalog_id = 0;            // HIP number
  Eigen::Vector3d direction_icrs;     // apparent (observed on the ground) unit vector, ICRS axes
  float v_mag = 99.0f;                // V magnitude
};

// One detection matched to one catalogue star.
struct StarObservation {
  // (16-byte aligned vectors first, then the doubles, then the 4-byte fields: 96 bytes without
  // padding; a series keeps millions.)
  Eigen::Vector2d measured_px;        // measured energy centre (px)
  // Where identification predicts the star (px): its attitude and camera (the nominal one with
  // the identified focal length, or the given calibration); NaN when not predicted.
  Eigen::Vector2d predicted_px{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  double sigma_px = 0.0;              // 1-sigma per axis (px); 0 = unknown
  double flux = 0.0;                  // detection flux
  Eigen::Vector3d direction_icrs;     // apparent unit vector, ICRS axes
  int detection_index = -1;           // index into the frame's detections
  uint32_t catalog_index = 0;         // index into Catalog::stars()
  uint32_t catalog_id = 0;            // HIP number
  float v_mag = 99.0f;                // V magnitude
  float b_v = 0.0f;                   // B-V (mag)
  char spectral_class = '?';          // O B A F G K M or '?'
};
static_assert(sizeof(StarObservation) <= 96, "StarObservation grew: a series keeps millions of them");

// Result of identifying one frame.
struct IdentifiedFrame {
  bool ok = false;                    // usable for calibration
  std::string reason;                 // why not, when !ok
  Eigen::Quaterniond cam_from_icrs = Eigen::Quaterniond::Identity();  // attitude found
  double focal_length_mm = 0.0;       // focal length fitted during identification (mm)
  double residual_rms_px = 0.0;       // RMS of the match residuals (px)
  int stars_detected = 0;             // detections on the frame
  std::vector<StarObservation> stars; // matched stars
};

}  // namespace starcal::identify
