#pragma once
// Test helpers for lost-in-space identification: catalogue stars (a minimal reader of the
// Hipparcos I/239 extract, or a random uniform sky) and simulated frames with known truth.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <random>
#include <string>
#include <vector>

#include "starcal/catalog/star.h"
#include "starcal/detect/detection.h"
#include "starcal/identify/lost_in_space.h"

namespace starcal::identify::testing {

// Path of the shared Hipparcos extract (V <= 6.6), or "" when the shared folder is absent.
std::string HipMainPath();
// Reads HIP number, V, RA/Dec (J1991.25) and proper motion from hip_main.dat(.gz) lines.
std::vector<catalog::CatalogStar> ReadHipMain(const std::string& path);
// Stars of the default Stellarium catalogue (via starcal_catalog) to max_magnitude; with
// all_records, also records without HIP number and multiple systems (the sky as imaged).
// Empty when the Stellarium files are absent.
std::vector<catalog::CatalogStar> StellariumStars(double max_magnitude, bool all_records);
// `count` stars uniform on the sphere, magnitudes with density rising like 10^(0.5 m) up to
// max_magnitude, epoch 2000, no proper motion.
std::vector<catalog::CatalogStar> RandomUniformSky(int count, double max_magnitude, uint32_t seed);

// How a simulated frame is degraded.
struct FrameNoise {
  double focal_error_fraction = 0.0;   // true f = nominal * (1 + this)
  bool flipped = false;                // mirrored columns (true parity flipped)
  double centroid_sigma_px = 0.5;      // Gaussian centroid noise per axis (px)
  double magnitude_error = 0.5;        // uniform magnitude error in [-this, +this]
  double missing_fraction = 0.05;      // stars dropped at random
  double false_fraction = 0.10;        // false stars added, as a fraction of the real ones
  double max_magnitude = 6.6;          // faintest star imaged
  double radial_distortion_px = 0.0;   // radial displacement at the sensor corner (px, k1 r^3)
  // Frames (this fraction, drawn per frame) with bright_blobs extended blobs (FWHM 6-20 px),
  // each 2-20 x brighter than the brightest star, every other one flagged kFlagNotStar (lit
  // foliage, the Moon's glare); every detection then carries FWHM (stars 2.2 px) and SNR.
  double bright_blob_frame_fraction = 0.0;
  int bright_blobs = 30;
};

// Simulated frame with truth.
struct SimulatedFrame {
  std::vector<detect::Detection> detections;
  std::vector<int> true_catalog_index;   // per detection: catalogue index, -1 = false star
  std::vector<uint32_t> true_catalog_id; // per detection: catalogue id, 0 = false or no id
  Eigen::Quaterniond cam_from_icrs;      // true attitude
  double focal_length_mm = 0.0;          // true focal length
};

// Random attitude (uniform on SO(3)).
Eigen::Quaterniond RandomAttitude(std::mt19937* rng);
// Projects `stars` (positions propagated to epoch_jyear) through a pinhole camera with the
// nominal geometry of `camera` and the degradations of `noise`.
SimulatedFrame SimulateFrame(const std::vector<catalog::CatalogStar>& stars,
                             const LisCamera& camera, const Eigen::Quaterniond& cam_from_icrs,
                             const FrameNoise& noise, double epoch_jyear, std::mt19937* rng);

// OG-VT (5120 x 3840, 6.4 um, 125 mm) and the 1024 x 768, 6.9 um, 35 mm camera.
LisCamera OgvtCamera();
LisCamera SmallCamera();

// Angle between two attitudes (radians).
double AttitudeErrorRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace starcal::identify::testing
