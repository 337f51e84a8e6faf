#pragma once
// The series manifest (SPEC section 4): camera, site, catalogue and frames of one or more
// series. Relative paths are resolved against the manifest's folder.
#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/astrometry/apparent_places.h"
#include "starcal/core/parity.h"
#include "starcal/core/rotation.h"
#include "starcal/detect/detection.h"
#include "starcal/image/colour.h"
#include "starcal/image/image.h"
#include "starcal/image/pixel_mask.h"

namespace starcal::series {

using ::starcal::Parity;  // image readout parity, core/parity.h
using ::starcal::ParityName;

// Nominal camera of the manifest.
struct CameraSpec {
  int width_px = 0;                // sensor width (px)
  int height_px = 0;               // sensor height (px)
  double pixel_pitch_um = 0.0;     // pixel pitch (um)
  // Nominal focal length (mm), a starting point (identification searches +-10 % around it);
  // absent when the manifest gives none or only a range (SPEC section 4).
  std::optional<double> focal_length_mm;
  // focal_length_range_mm [min, max] (mm): identification searches this range.
  std::optional<std::pair<double, double>> focal_length_range_mm;
  Parity parity = Parity::kAuto;
  // camera.bad_pixel_mask (SPEC section 4): the mask file (absolute; empty when not given) and
  // its bad pixels, read with the manifest (null when not given).
  std::string bad_pixel_mask_path;
  std::shared_ptr<const image::PixelMask> bad_pixel_mask;
  // camera.channel: which channel of colour image files is read ("sum" default, "red", "green",
  // "blue"; image/colour.h), for every frame and the dark frame.
  image::ColourChannel channel = image::ColourChannel::kSum;
  // camera.dark_frame: the dark frame (absolute path; empty when not given) and its pixels as
  // float32, read with the manifest (null when not given); subtracted from every image frame
  // before detection (image/fixed_pattern.h).
  std::string dark_frame_path;
  std::shared_ptr<const image::Image> dark_frame;
};

// Fields of view (deg, full angle across the sensor width) identification searches when the
// manifest gives neither focal_length_mm nor focal_length_range_mm (SPEC section 4).
constexpr double kSearchMinFovDeg = 2.0;
constexpr double kSearchMaxFovDeg = 60.0;

// The focal lengths (mm) identification searches for `camera`: nominal +-10 % when given, the
// range when given, else the focal lengths of a kSearchMinFovDeg..kSearchMaxFovDeg field.
std::pair<double, double> FocalSearchRangeMm(const CameraSpec& camera);

// The focal length (mm) to start from before identification: the nominal, else the
// geometric middle of FocalSearchRangeMm.
double StartingFocalLengthMm(const CameraSpec& camera);

// Which catalogue to read (resolved path; empty = the Stellarium default).
struct CatalogSpec {
  std::string path;                // file or folder, absolute after reading
  std::string format = "auto";     // auto | stellarium | hip_main | hip2
  std::string join_path;           // I/239 file to join with I/311
  double max_magnitude = 9.0;      // faintest V kept
};

// One frame of a series.
struct FrameSpec {
  std::string id;                  // unique frame id
  std::string series;              // series name (frames of one series share x0, y0, f)
  astrometry::UtcTime time;        // mid-exposure, UTC
  double exposure_ms = 0.0;        // exposure (ms), 0 when unknown
  std::map<std::string, double> temperatures_c;   // sensor name -> temperature (C)
  std::optional<double> platform_angle_deg;       // commanded platform angle (deg)
  std::optional<Pointing> pointing_hint;          // approximate boresight and roll
  // False when the hint gives no roll_deg (roll unknown: identification searches it; roll_rad 0).
  bool pointing_hint_has_roll = true;
  std::optional<Eigen::Vector3d> velocity_km_s;   // spacecraft velocity, GCRS (km/s)
  std::string image_path;          // absolute path of the image, or empty
  std::string detections_path;     // absolute path of the detections CSV, or empty
  // In memory instead of a file (library and Python callers): the frame's measured stars, or its
  // pixels (detected like an image file). A frame gives exactly one of detections,
  // detections_path, image and image_path (FrameStarsSource).
  std::shared_ptr<const std::vector<detect::Detection>> detections;
  std::shared_ptr<const image::Image> image;
};

// Where a frame's stars come from; throws InputError(frame id, ...) unless exactly one source is
// given.
enum class FrameStarsSource { kDetections, kDetectionsFile, kImage, kImageFile };
FrameStarsSource StarsSourceOf(const FrameSpec& frame);

// A whole manifest.
struct Manifest {
  std::string path;                // the manifest file
  std::string folder;              // its folder (base of relative paths)
  CameraSpec camera;
  std::optional<astrometry::Site> site;            // absent = camera in space at the geocentre
  std::optional<Eigen::Vector3d> velocity_km_s;    // top-level spacecraft velocity (km/s)
  CatalogSpec catalog;
  std::vector<FrameSpec> frames;
  nlohmann::json extra;            // free-text top-level keys (provenance_note), kept for provenance
  std::vector<std::string> warnings;  // unknown keys ignored under ManifestOptions::lenient
};

// What the frames carry: observed frames an image or detections; planned frames (`starcal
// plan`) only their pointing (pointing_hint required), neither an image nor detections.
// In-memory frames (library and Python callers) may give neither: the caller fills
// FrameSpec::detections or FrameSpec::image afterwards. A design manifest (`plan --design`)
// gives no frames at all (`frames` absent or empty): camera, site and catalogue only.
enum class FrameData { kObserved, kPlanned, kInMemory, kDesign };

// How a manifest is read.
struct ManifestOptions {
  // Unknown keys are warnings (Manifest::warnings) instead of errors (the CLI's --lenient).
  bool lenient = false;
  FrameData frame_data = FrameData::kObserved;
};

// Reads and validates a manifest. Throws InputError("<path>", "<problem>") naming the key,
// e.g. "m.json: frames[3].time_utc: missing", "m.json: frames[3].focal_lenght_mm: unknown
// key", a value out of its range, keys that conflict, or an image/detections path that is not
// a readable regular file.
Manifest ReadManifest(const std::string& path, const ManifestOptions& options = {});
// Parses a manifest from JSON text (source names it in errors; folder is the base of paths).
// With options.frame_data kInMemory, a frame may give neither 'image' nor 'detections': the
// caller (library or Python) attaches its FrameSpec::detections or ::image before the run.
Manifest ParseManifest(const std::string& text, const std::string& source,
                       const std::string& folder, const ManifestOptions& options = {});
// The manifest as JSON (paths made relative to `folder` when they lie below it).
nlohmann::json ManifestToJson(const Manifest& manifest, const std::string& folder);

}  // namespace starcal::series
