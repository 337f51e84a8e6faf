#pragma once
// Simulated calibration series (SPEC section 6, `starcal simulate`): the real sky from the
// catalogue at a date (ground or space), a true camera with principal-point offset,
// Brown-Conrady or polynomial distortion and a focal length that follows a temperature sensor,
// the paper's shooting modes, centroid noise, missed stars and false detections. Writes the
// manifest, one detections CSV per frame and truth.json.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/astrometry/apparent_places.h"
#include "starcal/camera/camera_model.h"
#include "starcal/catalog/catalog.h"
#include "starcal/sim/hostile_sky.h"
#include "starcal/sim/image_series.h"

namespace starcal::sim {

enum class ShootingMode { kRotation, kStatic };

struct SimulationOptions {
  // Camera (OG-VT preset by default: CMV20000, 5120 x 3840, 6.4 um, f = 125 mm).
  int width_px = 5120, height_px = 3840;
  double pixel_pitch_um = 6.4;
  double focal_length_mm = 125.0;          // true f at the reference temperature (mm)
  double nominal_focal_error = 0.0;        // manifest f = true f * (1 + this)
  Eigen::Vector2d principal_point_offset_um{18.0, -12.0};  // true (u0, v0) (um)
  Parity parity = Parity::kNormal;         // readout parity of the camera (kFlipped: mirrored)
  std::string distortion = "brown_conrady";  // brown_conrady | polynomial | none
  // Brown-Conrady k1, k2, k3, p1, p2 (dimensionless; normalised by the half diagonal).
  std::array<double, 5> brown_conrady{-1.1e-3, 2.0e-4, 0.0, 1.5e-5, -1.0e-5};
  // Series.
  ShootingMode mode = ShootingMode::kRotation;
  int frames = 72;
  int series = 1;                          // independent series (s01, s02, ...)
  double frame_interval_s = 8.0;           // time between frames (s)
  double rotation_step_deg = 10.0;         // platform step about the boresight (rotation mode)
  double series_gap_s = 3600.0;            // time between series starts (s)
  std::string start_utc = "2016-07-02T21:00:00.000Z";
  double exposure_ms = 1000.0;
  // Pointing: space = boresight RA/Dec; ground = azimuth/elevation of a fixed mount.
  double ra_deg = 280.0, dec_deg = 40.0, roll_deg = 0.0;
  std::optional<astrometry::Site> site;    // ground when set
  double azimuth_deg = 180.0, elevation_deg = 45.0;
  double pointing_hint_error_deg = 1.0;    // error of the manifest's pointing_hint (deg)
  // Stars.
  int stars_per_frame = 300;               // brightest N in the field
  double max_magnitude = 9.0;
  double centroid_sigma_um = 0.3;          // 1-sigma per axis (um) for the reference magnitude
  bool sigma_by_magnitude = false;         // sigma ~ 10^(0.2 (m - reference_magnitude))
  double reference_magnitude = 7.0;
  double missed_fraction = 0.0;            // detections dropped at random
  double false_fraction = 0.0;             // extra false detections (fraction of the stars)
  // Temperature: sensors T2, T3, T4; f follows T4 with the slope.
  double temperature_start_c = 20.0, temperature_end_c = 20.0;
  double temperature_reference_c = 20.0;
  double focal_slope_um_per_c = 1.2;
  // Lateral colour (spectral-class analyses): class letter -> radial displacement (um) of the
  // true position at the sensor half diagonal, proportional to the distance from the centre.
  std::map<char, double> lateral_colour_um;
  // Physics switches used to make the truth (the same as the calibrator's apparent places).
  astrometry::ApparentPlaceOptions physics;
  uint64_t seed = 1;
  HostileSkyOptions hostile;                // hot pixels, trails, planets, clouds, defocus
  // Rendered 16-bit FITS frames instead of detections CSVs (simulate --images).
  ImageSeriesOptions images;
  bool IsValid(std::string* error) const;
  // The tetra3 preset: the defaults with the camera of the real tetra3 frames (1024 x 768,
  // 6.9 um, f = 35 mm) and its simulated lens (principal point offset (25, -15) um, Brown-Conrady
  // k1 -2e-3, k2 2e-4, k3 0, p1 1e-5, p2 -1e-5).
  static SimulationOptions Tetra3();
};

// The true camera at the reference temperature.
camera::CameraModel TrueCamera(const SimulationOptions& options);

// A catalogue star that falls on the sensor.
struct StarOnSensor {
  uint32_t catalog_index;          // index into Catalog::stars()
  Eigen::Vector2d px;              // projected position (px)
  Eigen::Vector3d direction_icrs;  // apparent direction at the frame time (unit, ICRS axes)
};

// The catalogue stars `camera` sees at attitude cam_from_icrs at the time (and site) of
// `places`: in the cone of the half diagonal + 0.5 deg, in front of the camera, projected at
// least 2 px inside the sensor's edges; brightest first, at most max_stars. What the simulator
// puts on each frame, and what `starcal plan` predicts.
std::vector<StarOnSensor> StarsOnSensor(const catalog::Catalog& catalog, const astrometry::ApparentPlaces& places,
                                        const camera::CameraModel& camera, const Eigen::Quaterniond& cam_from_icrs,
                                        int max_stars);

// Time, platform angle and attitude of frame `frame_index` of series `series_index` of the
// series `options` describes (the paper's shooting modes: a platform turning about the boresight
// by rotation_step_deg per frame, or a fixed mount with the sky drifting): what `simulate`
// shoots and `plan --design` proposes.
struct FramePointing {
  double time_s = 0;                       // seconds after options.start_utc
  astrometry::UtcTime time;                // mid-exposure, UTC
  double platform_angle_deg = 0;           // platform reading, wrapped into [0, 360) deg
  Eigen::Quaterniond cam_from_icrs = Eigen::Quaterniond::Identity();
};
FramePointing PointingOfFrame(const SimulationOptions& options, int series_index, int frame_index);

// One simulated frame.
struct SimulatedFrame {
  std::string id, series;
  astrometry::UtcTime time;
  Eigen::Quaterniond cam_from_icrs;
  double focal_length_mm = 0;              // true f of this frame (mm)
  std::map<std::string, double> temperatures_c;
  double platform_angle_deg = 0;
  struct TrueStar {
    uint32_t catalog_id;
    Eigen::Vector2d true_px;               // before noise
    Eigen::Vector2d measured_px;
    float v_mag;
    bool detected;
  };
  std::vector<TrueStar> stars;
  int false_detections = 0;
};

// Simulates the series and writes manifest.json, frames/<id>.csv and truth.json into out_dir
// (atomically). Returns the frames. Throws OptionsError / Error.
std::vector<SimulatedFrame> SimulateSeries(const SimulationOptions& options,
                                           const catalog::Catalog& catalog,
                                           const catalog::CatalogOptions& catalog_options,
                                           const std::string& out_dir);

// Reads truth.json: the true camera (reference temperature), focal slope and per-frame truth.
struct Truth {
  camera::CameraModel camera;
  double focal_slope_um_per_c = 0, temperature_reference_c = 20;
  std::vector<std::string> frame_ids;
  std::vector<Eigen::Quaterniond> cam_from_icrs;
  std::vector<double> focal_length_mm;
};
// Throws InputError naming `path` for a file that is not such JSON, a missing or mistyped key,
// or a cam_from_icrs that is not 4 numbers forming a unit quaternion (to 1e-6).
Truth ReadTruth(const std::string& path);

}  // namespace starcal::sim
