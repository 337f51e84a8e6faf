#pragma once
// Internals of lost-in-space identification: the identification pinhole, attitude + focal
// fit, and verification of a hypothesis by predicting the catalogue stars in the field.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "starcal/detect/detection.h"
#include "starcal/identify/lost_in_space.h"
#include "starcal/identify/pattern_database.h"

namespace starcal::identify {

// Pinhole with the principal point at the sensor centre; mirror_x = -1 for flipped parity.
struct LisPinhole {
  double cx_px = 0.0, cy_px = 0.0;  // sensor centre (px)
  double focal_px = 1.0;            // focal length (px)
  double mirror_x = 1.0;            // +1 normal, -1 flipped
  int width_px = 0, height_px = 0;
  // Unit vector in the camera frame of pixel (x, y).
  Eigen::Vector3d CamVector(double x_px, double y_px) const;
  // Pixel of a camera-frame direction; false if behind the camera.
  bool Project(const Eigen::Vector3d& v_cam, double* x_px, double* y_px) const;
};

// A detection-star pair under test.
struct PixelStarPair {
  int detection_index = -1;
  uint32_t star_index = 0;
};

// Least-squares cam_from_icrs and focal length (pinhole->focal_px is updated) from pairs: the
// best rotation as start, then SolveAttitude (attitude_solver.h) in px, unweighted.
Eigen::Matrix3d FitAttitudeAndFocal(const std::vector<detect::Detection>& detections,
                                    const std::vector<PixelStarPair>& pairs,
                                    const PatternDatabase& db, LisPinhole* pinhole);

// Upper tail P(X >= successes) of Binomial(trials, p).
double BinomialUpperTail(int trials, int successes, double p);

// Detections bucketed on a pixel grid for neighbour search.
class DetectionGrid {
 public:
  DetectionGrid(const std::vector<detect::Detection>& detections,
                const std::vector<int>& usable, int width_px, int height_px, double cell_px);
  // Usable detections within radius_px of (x, y) (radius_px <= cell size).
  void Near(double x_px, double y_px, double radius_px, std::vector<int>* out) const;

 private:
  const std::vector<detect::Detection>& detections_;
  int cols_ = 1, rows_ = 1;
  double cell_px_ = 1.0;
  std::vector<std::vector<int>> cells_;
};

// Outcome of verifying one hypothesis.
struct Verification {
  bool accepted = false;
  Eigen::Matrix3d cam_from_icrs = Eigen::Matrix3d::Identity();
  double focal_px = 0.0;
  std::vector<LisMatch> matches;
  double false_match_probability = 1.0;  // already multiplied by the hypotheses count
  double residual_rms_px = 0.0;
  double match_radius_px = 0.0;
};

// Predicts the brightest catalogue stars in the field for cam_from_icrs/pinhole, matches them
// to detections (loose radius, refit, final radius) and computes the false-match probability.
Verification VerifyHypothesis(const std::vector<detect::Detection>& detections,
                              const std::vector<int>& usable, const DetectionGrid& grid,
                              const PatternDatabase& db, const LisOptions& options,
                              const Eigen::Matrix3d& cam_from_icrs, LisPinhole pinhole,
                              int hypotheses_tried);

}  // namespace starcal::identify
