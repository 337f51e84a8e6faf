#include "starcal/pipeline/identify_frames.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <cmath>
#include <mutex>
#include <thread>
#include <type_traits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/astrometry/utc_time.h"
#include "starcal/detect/detect.h"
#include "starcal/identify/guided_verify.h"
#include "starcal/identify/lost_in_space.h"
#include "starcal/identify/pattern_database.h"
#include "starcal/image/image_io.h"
#include "starcal/pipeline/pattern_databases.h"
#include "starcal/series/detections_csv.h"

namespace starcal::pipeline {

bool IdentifyOptions::IsValid(std::string* error) const {
  if (!guided.IsValid(error)) return false;
  if (!physics.IsValid(error)) return false;
  if (num_threads < 1) {
    if (error) *error = "threads must be >= 1";
    return false;
  }
  return detection.IsValid(error) && hot_pixels.IsValid(error) && fixed_pattern.IsValid(error);
}

void CheckDetectionOptionsApply(const series::Manifest& m, const IdentifyOptions& opt) {
  if (opt.detection_options_given.empty()) return;
  for (const auto& f : m.frames)
    if (!f.detections_path.empty() || f.detections)
      throw OptionsError(fmt::format("{}: frame {} of {} gives detections, not an image, so detection does not run",
                                     fmt::join(opt.detection_options_given, ", "), f.id, m.path));
}

camera::CameraModel NominalCamera(const series::Manifest& m) {
  camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  // auto: lost-in-space finds each frame's parity; normal until then.
  if (m.camera.parity == series::Parity::kFlipped) sensor.parity = Parity::kFlipped;
  return camera::CameraModel::Pinhole(sensor, series::StartingFocalLengthMm(m.camera), Eigen::Vector2d::Zero());
}

catalog::CatalogOptions CatalogOptionsFor(const series::Manifest& m) {
  catalog::CatalogOptions o;
  o.path = m.catalog.path;
  o.format = m.catalog.format;
  o.join_path = m.catalog.join_path;
  o.max_magnitude = m.catalog.max_magnitude;
  return o;
}

std::string ManifestPatternDatabasePath(const series::Manifest& m) {
  if (m.path.empty() || !std::filesystem::is_regular_file(m.path)) return "";
  nlohmann::json root = nlohmann::json::parse(ReadFile(m.path), nullptr, false);
  if (!root.is_object() || !root.contains("catalog") || !root["catalog"].is_object()) return "";
  const auto& c = root["catalog"];
  if (!c.contains("pattern_database")) return "";
  if (!c["pattern_database"].is_string())
    throw InputError(m.path, "catalog.pattern_database: not a string");
  const std::filesystem::path p = c["pattern_database"].get<std::string>();
  return (p.is_absolute() ? p : std::filesystem::path(m.folder) / p).lexically_normal().string();
}

namespace {

// A frame's report before identification: what the manifest says of it.
calibrate::FrameReport ReportOf(const series::FrameSpec& f) {
  calibrate::FrameReport r;
  r.frame_id = f.id;
  r.series = f.series;
  r.time_utc = f.time.iso;
  r.exposure_ms = f.exposure_ms;
  r.temperatures_c = f.temperatures_c;
  return r;
}

}  // namespace

DetectedSeries DetectSeriesForIdentification(const series::Manifest& m, const IdentifyOptions& opt,
                                             const Progress& progress) {
  DetectFramesOptions o;
  o.detect = opt.detection;
  o.num_threads = opt.num_threads;
  o.hot_pixel_map = opt.hot_pixel_map;
  o.hot_pixels = opt.hot_pixels;
  o.fixed_pattern = opt.fixed_pattern;
  SeriesDetection detected = DetectSeries(m, o, progress);
  DetectedSeries out;
  out.manifest = m;
  out.failed.resize(m.frames.size());
  for (size_t i = 0; i < m.frames.size(); ++i) {
    FrameStars& d = detected.frames[i];
    if (!d.detected && d.report.status == "ok") continue;  // given as detections: identified as given
    if (d.report.status != "ok") {
      calibrate::FrameReport r = ReportOf(m.frames[i]);
      r.status = calibrate::FrameStatusFromName(d.report.status).value_or(calibrate::FrameStatus::kUnreadable);
      r.reason = d.report.reason;
      out.failed[i] = std::move(r);
      continue;
    }
    series::FrameSpec& f = out.manifest.frames[i];
    f.detections = std::make_shared<const std::vector<detect::Detection>>(std::move(d.stars));
    f.image.reset();
    f.image_path.clear();
  }
  out.masks = std::move(detected.masks);
  return out;
}

namespace {

calibrate::FrameReport IdentifyOne(const series::Manifest& m, const series::FrameSpec& f, double focal_prior_mm,
                                   const catalog::Catalog& cat, const camera::CameraModel& cam_in,
                                   const std::function<const std::vector<const identify::PatternDatabase*>&()>& databases,
                                   const IdentifyOptions& opt) {
  camera::CameraModel cam = cam_in;
  calibrate::FrameReport r = ReportOf(f);
  std::vector<detect::Detection> dets;
  try {
    const series::FrameStarsSource source = series::StarsSourceOf(f);
    if (source == series::FrameStarsSource::kDetections) {
      dets = *f.detections;
    } else if (source == series::FrameStarsSource::kDetectionsFile) {
      dets = series::ReadDetectionsCsv(f.detections_path);
    } else {
      const std::string name = source == series::FrameStarsSource::kImage ? "frame " + f.id + " image" : f.image_path;
      image::Image read;
      if (source == series::FrameStarsSource::kImageFile)
        read = image::ReadImage(f.image_path, image::ReadOptions{m.camera.channel});
      const image::Image& img = source == series::FrameStarsSource::kImage ? *f.image : read;
      if (img.width_px() != m.camera.width_px || img.height_px() != m.camera.height_px) {
        r.status = calibrate::FrameStatus::kUnreadable;
        r.reason = fmt::format("{}: image is {} x {} px, the manifest's camera {} x {}", name,
                               img.width_px(), img.height_px(), m.camera.width_px, m.camera.height_px);
        return r;
      }
      detect::DetectSummary summary;
      const image::PixelMask* bad_pixels = m.camera.bad_pixel_mask.get();
      dets = source == series::FrameStarsSource::kImageFile
                 ? detect::DetectStars(std::move(read), opt.detection, &summary, bad_pixels)  // masked in place
                 : detect::DetectStars(img, opt.detection, &summary, bad_pixels);
      if (!summary.usable) {
        r.status = calibrate::FrameStatus::kUnusable;
        r.reason = name + ": " + summary.reason;
        return r;
      }
    }
  } catch (const InputError& e) {
    r.status = calibrate::FrameStatus::kUnreadable;
    r.reason = e.what();
    return r;
  }
  r.stars_detected = static_cast<int>(dets.size());
  // Identification time, without the wait for the pattern databases (built or read once per run).
  const auto started = std::chrono::steady_clock::now();
  double database_wait_ms = 0.0;
  auto stop_clock = [&]() {
    r.identification_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count() - database_wait_ms;
  };
  const astrometry::ApparentPlaces places(f.time, m.site, f.velocity_km_s, opt.physics);
  // Guided match near an attitude, against the catalogue stars of its field (left in cands); the
  // field from the nominal focal length, else from the camera's (lost-in-space's) one.
  std::vector<identify::CandidateStar> cands;
  auto match_near = [&](const Eigen::Quaterniond& hint, const identify::GuidedMatchOptions& guided) {
    const double half_diag = std::atan(std::hypot(m.camera.width_px, m.camera.height_px) * 0.5 *
                                       m.camera.pixel_pitch_um * 1e-3 /
                                       (m.camera.focal_length_mm.value_or(cam.focal_length_mm) * 0.85));
    const Eigen::Vector3d boresight = hint.inverse() * Eigen::Vector3d::UnitZ();
    const auto idx = cat.QueryCone(boresight, half_diag + opt.guided.max_pointing_error_deg * kDegToRad * 1.5);
    cands.clear();
    cands.reserve(idx.size());
    for (uint32_t i : idx) {
      const auto& s = cat.star(i);
      identify::CandidateStar c;
      c.catalog_index = i;
      c.catalog_id = s.id;
      c.direction_icrs = places.DirectionIcrs(s);
      c.v_mag = s.v_mag;
      cands.push_back(c);
    }
    return identify::GuidedMatch(dets, cands, cam, hint, guided);
  };
  // A pointing hint with its roll: the guided match near it, accepted only when verified (a hint
  // far from the truth may pair enough unrelated stars); otherwise lost-in-space, the reason kept.
  if (f.pointing_hint && f.pointing_hint_has_roll) {
    r.identification = match_near(CamFromIcrsFromPointing(*f.pointing_hint), opt.guided);
    const double p = identify::GuidedMatchFalseMatchProbability(r.identification, dets, cands, cam, opt.guided);
    if (r.identification.ok && p <= identify::LisOptions().max_false_match_probability) {
      r.identified_by = "hint";
      r.false_match_probability = p;
    } else {
      r.hint_note = r.identification.ok
                        ? fmt::format("hinted match not verified ({} stars, false-match probability {:.1e})",
                                      r.identification.stars.size(), p)
                        : "hinted match failed: " + r.identification.reason;
      r.identification = identify::IdentifiedFrame();
    }
  } else if (f.pointing_hint) {
    r.hint_note = "the hint gives no roll_deg: roll searched by lost-in-space";
  }
  const std::string hint_prefix = r.hint_note.empty() ? "" : r.hint_note + "; ";
  if (r.identified_by.empty()) {
    identify::GuidedMatchOptions guided = opt.guided;
    // Lost in space: pattern identification, then the guided match refines from its answer.
    identify::LisCamera lc = LisCameraFor(m);
    if (opt.camera) lc.parity = opt.camera->sensor.parity;  // a given camera's parity holds
    const auto waiting = std::chrono::steady_clock::now();
    const std::vector<const identify::PatternDatabase*>& lis_databases = databases();
    database_wait_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - waiting).count();
    // A series' later frames: searched near the f its first frame found (a few trial scales).
    const identify::LisResult lis =
        focal_prior_mm > 0 ? identify::IdentifyLostInSpaceNearFocal(dets, lc, lis_databases, identify::LisOptions(),
                                                                    focal_prior_mm)
                           : identify::IdentifyLostInSpace(dets, lc, lis_databases);
    stop_clock();
    if (!lis.identified()) {
      r.status = calibrate::FrameStatus::kUnidentified;
      r.reason = hint_prefix + "lost-in-space: " + lis.reason;
      return r;
    }
    cam.sensor.parity = lis.parity;  // the guided refinement and the predictions use what was found
    r.false_match_probability = lis.false_match_probability;
    cam.focal_length_mm = lis.focal_length_mm;
    guided.max_pointing_error_deg = 0.3;
    guided.max_focal_error = 0.01;
    r.identification = match_near(lis.cam_from_icrs, guided);
    if (r.identification.ok) r.identified_by = "lost_in_space";
  }
  stop_clock();
  if (!r.identification.ok) {
    r.status = calibrate::FrameStatus::kUnidentified;
    r.reason = hint_prefix + r.identification.reason;
    return r;
  }
  // Predictions of the identified stars with the identification's attitude and camera.
  camera::CameraModel predicting = cam;
  predicting.focal_length_mm = r.identification.focal_length_mm;
  const Eigen::Matrix3d cam_from_icrs = r.identification.cam_from_icrs.toRotationMatrix();
  for (auto& o : r.identification.stars) {
    const auto& s = cat.star(o.catalog_index);
    o.b_v = s.has_b_v ? s.b_v : NAN;
    o.spectral_class = s.spectral_class;
    if (const auto px = predicting.PixelFromDirection(cam_from_icrs * o.direction_icrs)) o.predicted_px = *px;
  }
  r.identification_rms_um = r.identification.residual_rms_px * m.camera.pixel_pitch_um;
  r.parity = cam.sensor.parity;
  return r;
}

}  // namespace

std::vector<calibrate::FrameReport> IdentifyFrames(const series::Manifest& m_in,
                                                   const catalog::Catalog& cat,
                                                   const IdentifyOptions& opt,
                                                   const Progress& progress, IdentifyOutcome* outcome) {
  std::string why;
  if (!opt.IsValid(&why)) throw OptionsError("identify: " + why);
  CheckDetectionOptionsApply(m_in, opt);
  // Image frames with the series hot-pixel map: all detected first (the first half of the
  // progress), then identified from their in-memory detections.
  std::optional<DetectedSeries> detected;
  const int n_in = static_cast<int>(m_in.frames.size());
  Progress identify_progress = progress;
  if (NeedsSeriesDetection(m_in, opt.hot_pixel_map, opt.fixed_pattern)) {
    Progress detect_progress;
    if (progress) {
      detect_progress = [&](int done, int) { progress(done, 2 * n_in); };
      identify_progress = [&](int done, int) { progress(n_in + done, 2 * n_in); };
    }
    detected = DetectSeriesForIdentification(m_in, opt, detect_progress);
    if (outcome != nullptr) outcome->masks = detected->masks;
  }
  const series::Manifest& m = detected ? detected->manifest : m_in;
  const camera::CameraModel cam = opt.camera ? *opt.camera : NominalCamera(m);
  if (opt.camera && m.camera.parity != series::Parity::kAuto && m.camera.parity != cam.sensor.parity)
    throw InputError(m.path, fmt::format("camera.parity is {}, the given camera's (calibration's) {}",
                                         ParityName(m.camera.parity), ParityName(cam.sensor.parity)));
  const int n = static_cast<int>(m.frames.size());
  // The pattern databases, built (or loaded) once, when a frame first needs lost-in-space: a
  // frame without pointing hint, or one whose hinted match failed (SeriesLisDatabases).
  // With no nominal focal length a pointing hint cannot be matched (the guided match needs f):
  // such frames are identified lost-in-space, which finds f (docs/identification.md).
  const bool hints_usable = m.camera.focal_length_mm.has_value();
  const std::shared_ptr<SeriesLisDatabases> lis_databases =
      opt.lis_databases ? opt.lis_databases : std::make_shared<SeriesLisDatabases>(m, cat, opt.pattern_database_path);
  const std::function<const std::vector<const identify::PatternDatabase*>&()> database_getter =
      [&]() -> const std::vector<const identify::PatternDatabase*>& { return lis_databases->Get(); };
  std::vector<calibrate::FrameReport> out(n);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr failure;
  std::mutex failure_mutex;
  // Without a nominal focal length, the frames are identified in manifest order, one at a time,
  // until one is identified lost in space; the others are then searched near its f first
  // (IdentifyLostInSpaceNearFocal; over the whole range when that fails), in parallel. Both the
  // order and the prior depend on the manifest alone, so results do not depend on the threads.
  double focal_prior_mm = opt.lis_focal_prior_mm;
  const bool find_prior = focal_prior_mm == 0.0 && !m.camera.focal_length_mm && !opt.camera;
  auto identify_frame = [&](int i, double prior_mm) {
    if (detected && detected->failed[i]) {
      out[i] = *detected->failed[i];
    } else if (hints_usable || !m.frames[i].pointing_hint) {
      out[i] = IdentifyOne(m, m.frames[i], prior_mm, cat, cam, database_getter, opt);
    } else {
      series::FrameSpec lost = m.frames[i];
      lost.pointing_hint.reset();
      out[i] = IdentifyOne(m, lost, prior_mm, cat, cam, database_getter, opt);
      out[i].hint_note = "no focal length given: the hint is not used, lost-in-space finds f";
    }
  };
  auto report_progress = [&]() {
    const int d = ++done;
    if (identify_progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      identify_progress(d, n);
    }
  };
  if (find_prior) {
    focal_prior_mm = -1.0;  // none until a frame is identified
    for (int i = 0; i < n && focal_prior_mm < 0; ++i) {
      identify_frame(i, 0.0);
      next = i + 1;
      report_progress();
      if (out[i].status == calibrate::FrameStatus::kOk && out[i].identified_by == "lost_in_space")
        focal_prior_mm = out[i].identification.focal_length_mm;
    }
  }
  const double prior_mm = std::max(0.0, focal_prior_mm);
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        identify_frame(i, prior_mm);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
      report_progress();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < opt.num_threads; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  if (outcome != nullptr && !opt.lis_databases)  // (none unless a frame needed the databases)
    outcome->warnings.insert(outcome->warnings.end(), lis_databases->warnings().begin(), lis_databases->warnings().end());
  return out;
}

SeriesLisDatabases::SeriesLisDatabases(const series::Manifest& manifest, const catalog::Catalog& catalog,
                                       std::string database_path)
    : catalog_(catalog), database_path_(std::move(database_path)) {
  manifest_ = manifest;
  manifest_.frames.clear();
  if (!manifest.frames.empty()) {
    const bool hints_usable = manifest.camera.focal_length_mm.has_value();
    const series::FrameSpec* epoch_frame = &manifest.frames.front();
    for (const auto& f : manifest.frames)
      if (!f.pointing_hint || !hints_usable) {
        epoch_frame = &f;
        break;
      }
    epoch_jyear_ = astrometry::JulianYearTT(epoch_frame->time);
  }
}

const std::vector<const identify::PatternDatabase*>& SeriesLisDatabases::Get() {
  std::call_once(once_, [&]() {
    const std::string path = database_path_.empty() ? ManifestPatternDatabasePath(manifest_) : database_path_;
    databases_ = PatternDatabasesFor(manifest_, catalog_, epoch_jyear_, path);
    view_ = databases_.View();
  });
  return view_;
}

double MeanIdentifiedFocalLengthMm(const std::vector<calibrate::FrameReport>& reports, double fallback_mm) {
  double sum = 0;
  int n = 0;
  for (const auto& r : reports)
    if (r.status == calibrate::FrameStatus::kOk && r.identification.ok) {
      sum += r.identification.focal_length_mm;
      ++n;
    }
  return n ? sum / n : fallback_mm;
}

namespace {

// The frames of the identified reports; their stars copied, or moved out of the reports.
template <typename Reports>
std::vector<calibrate::CalibrationFrame> FramesOfReports(Reports& reports, std::vector<int>* frame_of_report) {
  std::vector<calibrate::CalibrationFrame> out;
  frame_of_report->assign(reports.size(), -1);
  for (size_t i = 0; i < reports.size(); ++i) {
    auto& r = reports[i];
    if (r.status != calibrate::FrameStatus::kOk || !r.identification.ok) continue;
    calibrate::CalibrationFrame f;
    f.frame_id = r.frame_id;
    f.series = r.series;
    f.exposure_ms = r.exposure_ms;
    f.temperatures_c = r.temperatures_c;
    f.cam_from_icrs = r.identification.cam_from_icrs;
    if constexpr (std::is_const_v<Reports>) f.stars = r.identification.stars;
    else f.stars = std::move(r.identification.stars);
    (*frame_of_report)[i] = static_cast<int>(out.size());
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace

std::vector<calibrate::CalibrationFrame> CalibrationFrames(
    const std::vector<calibrate::FrameReport>& reports, std::vector<int>* frame_of_report) {
  return FramesOfReports(reports, frame_of_report);
}

std::vector<calibrate::CalibrationFrame> TakeCalibrationFrames(std::vector<calibrate::FrameReport>* reports,
                                                               std::vector<int>* frame_of_report) {
  return FramesOfReports(*reports, frame_of_report);
}

}  // namespace starcal::pipeline
