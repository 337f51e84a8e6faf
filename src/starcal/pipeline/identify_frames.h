#pragma once
// Identification of every frame of a manifest: read the detections (CSV, or detect stars on the
// image), compute the apparent places of the catalogue stars at the frame time (ERFA, site and
// weather of the manifest), match them near the pointing hint (guided) and refine the attitude
// and focal length. Frames that cannot be used are reported with the reason, never dropped.
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "starcal/astrometry/apparent_places.h"
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_io.h"
#include "starcal/camera/camera_model.h"
#include "starcal/catalog/catalog.h"
#include "starcal/detect/detect_options.h"
#include "starcal/identify/guided_match.h"
#include "starcal/identify/pattern_database.h"
#include "starcal/pipeline/pattern_databases.h"
#include "starcal/pipeline/progress.h"
#include "starcal/pipeline/series_detection.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

class SeriesLisDatabases;

struct IdentifyOptions {
  identify::GuidedMatchOptions guided;
  astrometry::ApparentPlaceOptions physics;   // apparent-place switches (refraction etc.)
  // Camera used to project catalogue stars; empty focal length = the manifest's nominal pinhole.
  std::optional<camera::CameraModel> camera;
  int num_threads = 1;
  // Lost-in-space pattern database file (`starcal catalog build`); empty = the manifest's
  // catalog.pattern_database, and when that is absent too, one is built in memory.
  std::string pattern_database_path;
  // Star detection on image frames (`starcal detect`'s options). `detection_options_given`
  // names the ones the caller set (e.g. "--threshold-sigma"): IdentifyFrames refuses them
  // (OptionsError) when a frame gives detections instead of an image, as detection does not run.
  detect::DetectOptions detection;
  std::vector<std::string> detection_options_given;
  // The series hot-pixel map on image frames (series_detection.h): every image frame is detected
  // first, the map built from all of them and masked, then the frames are identified.
  bool hot_pixel_map = true;
  detect::HotPixelMapOptions hot_pixels;
  // The series median frame (fixed_pattern_series.h); with it, or a camera.dark_frame, the image
  // frames are detected as a series first too.
  FixedPatternOptions fixed_pattern;
  // The lost-in-space databases, shared by several IdentifyFrames calls of one series (a
  // resumed run's batches); null = each call builds or reads its own when a frame needs them.
  std::shared_ptr<SeriesLisDatabases> lis_databases;
  // Without a nominal focal length: the f (mm) near which lost-in-space searches first (then
  // the whole range); 0 = the f of the series' first frame identified lost in space (frames in
  // manifest order, one at a time until then); < 0 = none, every frame over the whole range.
  double lis_focal_prior_mm = 0.0;
  bool IsValid(std::string* error) const;
};

// What identification of a series found besides the frames' reports.
struct IdentifyOutcome {
  SeriesMasks masks;                  // image frames: what the series detection masked
  std::vector<std::string> warnings;  // pattern-database cache files rebuilt or not written, one line each
};

// The lost-in-space pattern databases of a series, built (or read from the cache) once, when a
// frame first needs them. Their epoch is that of the manifest's first frame identified lost in
// space (the first without a usable pointing hint, else the first frame).
class SeriesLisDatabases {
 public:
  // `database_path` "" = the manifest's catalog.pattern_database, else built or cached.
  SeriesLisDatabases(const series::Manifest& manifest, const catalog::Catalog& catalog, std::string database_path);
  // The databases, in ascending pattern field; thread-safe; the first call builds or reads them.
  const std::vector<const identify::PatternDatabase*>& Get();
  // Warnings of building or reading them (empty until Get is first called).
  const std::vector<std::string>& warnings() const { return databases_.warnings; }

 private:
  series::Manifest manifest_;  // the camera and catalogue (no frames)
  const catalog::Catalog& catalog_;
  std::string database_path_;
  double epoch_jyear_ = 2000.0;
  std::once_flag once_;
  LisDatabases databases_;
  std::vector<const identify::PatternDatabase*> view_;
};

// Throws OptionsError when options.detection_options_given is not empty and some frame of the
// manifest gives detections (a CSV or in memory) rather than an image.
void CheckDetectionOptionsApply(const series::Manifest& manifest, const IdentifyOptions& options);

// The manifest's nominal camera: a pinhole at the sensor centre with the nominal f.
camera::CameraModel NominalCamera(const series::Manifest& manifest);

// Identifies every frame. Frame-level problems (unreadable file, too few stars) are reported in
// the FrameReport status/reason; only a broken catalogue or options throw. With image frames and
// options.hot_pixel_map, the frames are detected first (DetectSeriesForIdentification);
// progress then counts both passes. `outcome` (may be null) gets the masks applied and the
// warnings (the library prints nothing).
std::vector<calibrate::FrameReport> IdentifyFrames(const series::Manifest& manifest,
                                                   const catalog::Catalog& catalog,
                                                   const IdentifyOptions& options,
                                                   const Progress& progress = nullptr,
                                                   IdentifyOutcome* outcome = nullptr);

// The frames of a series as identification reads them after the series detection: image
// frames that gave stars become in-memory detections (FrameSpec::detections); a frame that
// detection could not use (unreadable, unusable) has its report here, in manifest order.
struct DetectedSeries {
  series::Manifest manifest;                                   // the frames to identify
  std::vector<std::optional<calibrate::FrameReport>> failed;   // per frame: set when not usable
  SeriesMasks masks;                                           // what was masked
};

// Detects every image frame of `manifest` with options.detection, camera.bad_pixel_mask and
// the series hot-pixel map (DetectSeries), on options.num_threads threads.
DetectedSeries DetectSeriesForIdentification(const series::Manifest& manifest, const IdentifyOptions& options,
                                             const Progress& progress = nullptr);

// The identified frames as calibrator input (status "ok" only); frame_of_report[i] is the
// index into the returned vector of report i, or -1.
std::vector<calibrate::CalibrationFrame> CalibrationFrames(
    const std::vector<calibrate::FrameReport>& reports, std::vector<int>* frame_of_report);
// The same, the stars moved out of the reports into the frames (the reports of the frames keep
// no stars: calibrate::IdentifiedStars reads them from the frames), so a long series holds them once.
std::vector<calibrate::CalibrationFrame> TakeCalibrationFrames(std::vector<calibrate::FrameReport>* reports,
                                                               std::vector<int>* frame_of_report);

// The manifest's catalog.pattern_database, resolved against its folder ("" when absent). Read
// from the manifest file itself (series::CatalogSpec does not carry the key yet).
std::string ManifestPatternDatabasePath(const series::Manifest& manifest);

// Mean focal length (mm) fitted by the identification of the usable frames (a better start
// for calibration than the nominal one); `fallback_mm` when no frame is usable.
double MeanIdentifiedFocalLengthMm(const std::vector<calibrate::FrameReport>& reports, double fallback_mm);

// Catalogue options from the manifest's catalogue block.
catalog::CatalogOptions CatalogOptionsFor(const series::Manifest& manifest);

}  // namespace starcal::pipeline
