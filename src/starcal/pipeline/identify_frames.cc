#include "starcal/pipeline/identify_frames.h"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <cmath>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/astrometry/utc_time.h"
#include "starcal/detect/detect.h"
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
  return true;
}

camera::CameraModel NominalCamera(const series::Manifest& m) {
  camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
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

calibrate::FrameReport IdentifyOne(const series::Manifest& m, const series::FrameSpec& f,
                                   const catalog::Catalog& cat, const camera::CameraModel& cam_in,
                                   const std::vector<const identify::PatternDatabase*>& databases,
                                   const IdentifyOptions& opt) {
  camera::CameraModel cam = cam_in;
  calibrate::FrameReport r;
  r.frame_id = f.id;
  r.series = f.series;
  r.time_utc = f.time.iso;
  r.exposure_ms = f.exposure_ms;
  r.temperatures_c = f.temperatures_c;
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
      if (source == series::FrameStarsSource::kImageFile) read = image::ReadImage(f.image_path);
      const image::Image& img = source == series::FrameStarsSource::kImage ? *f.image : read;
      if (img.width_px() != m.camera.width_px || img.height_px() != m.camera.height_px) {
        r.status = "unreadable";
        r.reason = fmt::format("{}: image is {} x {} px, the manifest's camera {} x {}", name,
                               img.width_px(), img.height_px(), m.camera.width_px, m.camera.height_px);
        return r;
      }
      detect::DetectSummary summary;
      dets = detect::DetectStars(img, detect::DetectOptions(), &summary);
      if (!summary.usable) {
        r.status = "unusable";
        r.reason = name + ": " + summary.reason;
        return r;
      }
    }
  } catch (const InputError& e) {
    r.status = "unreadable";
    r.reason = e.what();
    return r;
  }
  r.stars_detected = static_cast<int>(dets.size());
  Eigen::Quaterniond hint;
  identify::GuidedMatchOptions guided = opt.guided;
  if (f.pointing_hint) {
    hint = CamFromIcrsFromPointing(*f.pointing_hint);
  } else {
    // Lost in space: pattern identification, then the guided match refines from its answer.
    const identify::LisCamera lc = LisCameraFor(m);
    const identify::LisResult lis = identify::IdentifyLostInSpace(dets, lc, databases);
    if (!lis.identified()) {
      r.status = "unidentified";
      r.reason = "lost-in-space: " + lis.reason;
      return r;
    }
    if (lis.parity == identify::Parity::kFlipped) {
      r.status = "unidentified";
      r.reason = "lost-in-space found a mirrored image; flipped parity is not yet supported by calibration";
      return r;
    }
    hint = lis.cam_from_icrs;
    r.false_match_probability = lis.false_match_probability;
    cam.focal_length_mm = lis.focal_length_mm;
    guided.max_pointing_error_deg = 0.3;
    guided.max_focal_error = 0.01;
  }
  const astrometry::ApparentPlaces places(f.time, m.site, f.velocity_km_s, opt.physics);
  const double half_diag = std::atan(std::hypot(m.camera.width_px, m.camera.height_px) * 0.5 *
                                     m.camera.pixel_pitch_um * 1e-3 / (m.camera.focal_length_mm.value_or(cam.focal_length_mm) * 0.85));
  const Eigen::Vector3d boresight = hint.inverse() * Eigen::Vector3d::UnitZ();
  const auto idx = cat.QueryCone(boresight, half_diag + opt.guided.max_pointing_error_deg * kDegToRad * 1.5);
  std::vector<identify::CandidateStar> cands;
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
  r.identification = identify::GuidedMatch(dets, cands, cam, hint, guided);
  if (!r.identification.ok) {
    r.status = "unidentified";
    r.reason = r.identification.reason;
    return r;
  }
  for (auto& o : r.identification.stars) {
    const auto& s = cat.star(o.catalog_index);
    o.b_v = s.has_b_v ? s.b_v : NAN;
    o.spectral_class = s.spectral_class;
  }
  r.identification_rms_um = r.identification.residual_rms_px * m.camera.pixel_pitch_um;
  return r;
}

}  // namespace

std::vector<calibrate::FrameReport> IdentifyFrames(const series::Manifest& m,
                                                   const catalog::Catalog& cat,
                                                   const IdentifyOptions& opt,
                                                   const Progress& progress) {
  std::string why;
  if (!opt.IsValid(&why)) throw OptionsError("identify: " + why);
  const camera::CameraModel cam = opt.camera ? *opt.camera : NominalCamera(m);
  const int n = static_cast<int>(m.frames.size());
  // With no nominal focal length a pointing hint cannot be matched (the guided match needs f):
  // such frames are identified lost-in-space, which finds f (docs/identification.md).
  const bool hints_usable = m.camera.focal_length_mm.has_value();
  // Pattern databases only when some frame is identified lost-in-space.
  LisDatabases databases;
  for (const auto& f : m.frames)
    if (!f.pointing_hint || !hints_usable) {
      const std::string db_path =
          opt.pattern_database_path.empty() ? ManifestPatternDatabasePath(m) : opt.pattern_database_path;
      databases = PatternDatabasesFor(m, cat, astrometry::JulianYearTT(f.time), db_path);
      for (const std::string& w : databases.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
      break;
    }
  const std::vector<const identify::PatternDatabase*> database_view = databases.View();
  std::vector<calibrate::FrameReport> out(n);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        if (hints_usable || !m.frames[i].pointing_hint) {
          out[i] = IdentifyOne(m, m.frames[i], cat, cam, database_view, opt);
        } else {
          series::FrameSpec lost = m.frames[i];
          lost.pointing_hint.reset();
          out[i] = IdentifyOne(m, lost, cat, cam, database_view, opt);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
      const int d = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(d, n);
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < opt.num_threads; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

double MeanIdentifiedFocalLengthMm(const std::vector<calibrate::FrameReport>& reports, double fallback_mm) {
  double sum = 0;
  int n = 0;
  for (const auto& r : reports)
    if (r.status == "ok" && r.identification.ok) {
      sum += r.identification.focal_length_mm;
      ++n;
    }
  return n ? sum / n : fallback_mm;
}

std::vector<calibrate::CalibrationFrame> CalibrationFrames(
    const std::vector<calibrate::FrameReport>& reports, std::vector<int>* frame_of_report) {
  std::vector<calibrate::CalibrationFrame> out;
  frame_of_report->assign(reports.size(), -1);
  for (size_t i = 0; i < reports.size(); ++i) {
    const auto& r = reports[i];
    if (r.status != "ok" || !r.identification.ok) continue;
    calibrate::CalibrationFrame f;
    f.frame_id = r.frame_id;
    f.series = r.series;
    f.exposure_ms = r.exposure_ms;
    f.temperatures_c = r.temperatures_c;
    f.cam_from_icrs = r.identification.cam_from_icrs;
    f.stars = r.identification.stars;
    (*frame_of_report)[i] = static_cast<int>(out.size());
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace starcal::pipeline
