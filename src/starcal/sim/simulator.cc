#include "starcal/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <fmt/format.h>

#include "starcal/astrometry/az_el_camera.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/detect/detection.h"
#include "starcal/image/image_budget.h"
#include "starcal/series/detections_csv.h"
#include "starcal/series/manifest.h"
#include "starcal/sim/image_series.h"

namespace starcal::sim {

using nlohmann::json;

SimulationOptions SimulationOptions::Tetra3() {
  SimulationOptions o;
  o.width_px = 1024;
  o.height_px = 768;
  o.pixel_pitch_um = 6.9;
  o.focal_length_mm = 35.0;
  o.principal_point_offset_um = {25.0, -15.0};
  o.brown_conrady = {-2.0e-3, 2.0e-4, 0.0, 1.0e-5, -1.0e-5};
  return o;
}

bool SimulationOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (width_px < 16 || height_px < 16 || width_px > 100000 || height_px > 100000)
    return fail("sensor size must be 16..100000 px");
  if (!(pixel_pitch_um > 0.1 && pixel_pitch_um < 100)) return fail("pixel pitch must be in (0.1, 100) um");
  if (!(focal_length_mm > 1 && focal_length_mm < 10000)) return fail("focal length must be in (1, 10000) mm");
  if (!(std::abs(nominal_focal_error) < 0.5)) return fail("nominal focal error must be within +-50%");
  if (distortion != "brown_conrady" && distortion != "polynomial" && distortion != "none")
    return fail("distortion must be brown_conrady, polynomial or none");
  if (frames < 1 || frames > 100000) return fail("frames must be in [1, 100000]");
  if (series < 1 || series > 1000) return fail("series must be in [1, 1000]");
  if (!(frame_interval_s >= 0)) return fail("frame interval must be >= 0 s");
  if (stars_per_frame < 3) return fail("stars per frame must be >= 3");
  if (!(centroid_sigma_um >= 0)) return fail("centroid sigma must be >= 0");
  if (missed_fraction < 0 || missed_fraction >= 1) return fail("missed fraction must be in [0, 1)");
  if (false_fraction < 0 || false_fraction > 10) return fail("false fraction must be in [0, 10]");
  if (std::abs(dec_deg) > 90) return fail("dec must be in [-90, 90]");
  if (parity != Parity::kNormal && parity != Parity::kFlipped) return fail("parity must be normal or flipped");
  if (hostile.enabled && !hostile.IsValid(error)) return false;
  if (images.enabled && !images.IsValid(error)) return false;
  if (images.enabled) {  // rendering holds the expected electrons (float) and the frame (uint16)
    try {
      image::CheckImageBudget("--images", width_px, height_px, 4 + 2);
    } catch (const InputError& e) {
      return fail(e.problem());
    }
  }
  if (images.enabled && !(exposure_ms > 0)) return fail("rendered images need an exposure > 0 ms");
  if (site && (elevation_deg < 5 || elevation_deg > 90)) return fail("elevation must be in [5, 90] deg");
  return true;
}

camera::CameraModel TrueCamera(const SimulationOptions& o) {
  camera::SensorGeometry sensor{o.width_px, o.height_px, o.pixel_pitch_um, o.parity};
  const Eigen::Vector2d pp = o.principal_point_offset_um * 1e-3;
  if (o.distortion == "brown_conrady")
    return camera::CameraModel::BrownConrady(sensor, o.focal_length_mm, pp, o.brown_conrady);
  if (o.distortion == "polynomial") {
    // A smooth degree-5 field of a few um: radial cubic and quintic plus a little coma-like term.
    const int nt = camera::PolynomialDistortion::NumTerms(5);
    Eigen::VectorXd full = Eigen::VectorXd::Zero(2 * nt);
    auto idx = [](int i, int j) { return camera::PolynomialDistortion::TermIndex(i, j); };
    const double a3 = -3.0, a5 = 0.8;  // um at the normalisation radius
    full[idx(3, 0)] = a3; full[idx(1, 2)] = a3; full[nt + idx(2, 1)] = a3; full[nt + idx(0, 3)] = a3;
    full[idx(5, 0)] = a5; full[idx(3, 2)] = 2 * a5; full[idx(1, 4)] = a5;
    full[nt + idx(4, 1)] = a5; full[nt + idx(2, 3)] = 2 * a5; full[nt + idx(0, 5)] = a5;
    full[idx(2, 1)] = 0.4; full[nt + idx(1, 2)] = -0.3;
    return camera::CameraModel::Polynomial(sensor, o.focal_length_mm, pp, 5, full);
  }
  return camera::CameraModel::Pinhole(sensor, o.focal_length_mm, pp);
}

std::vector<StarOnSensor> StarsOnSensor(const catalog::Catalog& cat, const astrometry::ApparentPlaces& places,
                                        const camera::CameraModel& cam, const Eigen::Quaterniond& cam_from_icrs,
                                        int max_stars) {
  const camera::SensorGeometry& sensor = cam.sensor;
  const double half_diag_rad = std::atan(std::hypot(sensor.width_px, sensor.height_px) * 0.5 *
                                         sensor.pixel_pitch_um * 1e-3 / cam.focal_length_mm);
  const Eigen::Vector3d boresight = cam_from_icrs.inverse() * Eigen::Vector3d::UnitZ();
  std::vector<StarOnSensor> seen;
  for (uint32_t ci : cat.QueryCone(boresight, half_diag_rad + 0.5 * kDegToRad)) {
    const Eigen::Vector3d d = places.DirectionIcrs(cat.star(ci));
    const Eigen::Vector3d v = cam_from_icrs * d;
    if (v.z() <= 0) continue;
    const auto px = cam.PixelFromDirection(v);
    if (!px || px->x() < 2 || px->y() < 2 || px->x() > sensor.width_px - 3 || px->y() > sensor.height_px - 3)
      continue;
    seen.push_back({ci, *px, d});
  }
  std::sort(seen.begin(), seen.end(), [&](const StarOnSensor& a, const StarOnSensor& b) {
    return cat.star(a.catalog_index).v_mag < cat.star(b.catalog_index).v_mag;
  });
  if (seen.size() > static_cast<size_t>(std::max(max_stars, 0))) seen.resize(std::max(max_stars, 0));
  return seen;
}

namespace {

json QuatJson(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

}  // namespace

FramePointing PointingOfFrame(const SimulationOptions& o, int series_index, int frame_index) {
  FramePointing p;
  p.time_s = series_index * o.series_gap_s + frame_index * o.frame_interval_s;
  p.time = astrometry::AddSeconds(astrometry::ParseUtc(o.start_utc), p.time_s);
  // The platform turns about the boresight by the step per frame. Its angle reading is an angle:
  // reported wrapped into [0, 360) deg, so long series stay within the manifest's accepted range
  // (a 720-frame, 10 deg series turns 20 times); the attitude uses the unwrapped angle (the
  // same rotation, and the same quaternion sign as before the wrap).
  const double angle_deg = o.mode == ShootingMode::kRotation ? frame_index * o.rotation_step_deg : 0.0;
  p.platform_angle_deg = std::fmod(angle_deg, 360.0);
  if (p.platform_angle_deg < 0.0) p.platform_angle_deg += 360.0;
  const Eigen::Quaterniond platform(Eigen::AngleAxisd(angle_deg * kDegToRad, Eigen::Vector3d::UnitZ()));
  if (o.site) {
    const astrometry::ApparentPlaces places(p.time, o.site, std::nullopt, o.physics);
    p.cam_from_icrs =
        (platform * astrometry::CamFromIcrsForAzElCamera(places, o.azimuth_deg, o.elevation_deg, o.roll_deg))
            .normalized();
  } else {
    // Space: inertial pointing; in static mode the sky drifts as for an Earth-fixed mount.
    const Eigen::Quaterniond space_base =
        CamFromIcrsFromPointing({o.ra_deg * kDegToRad, o.dec_deg * kDegToRad, o.roll_deg * kDegToRad});
    const double drift = o.mode == ShootingMode::kStatic ? kEarthSiderealRateRadPerS * p.time_s : 0.0;
    p.cam_from_icrs =
        (platform * space_base * Eigen::Quaterniond(Eigen::AngleAxisd(drift, Eigen::Vector3d::UnitZ()))).normalized();
  }
  return p;
}

std::vector<SimulatedFrame> SimulateSeries(const SimulationOptions& o, const catalog::Catalog& cat,
                                           const catalog::CatalogOptions& catalog_options,
                                           const std::string& out_dir) {
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError("simulate: " + why);
  MakeDirectories(out_dir + "/frames");
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const camera::CameraModel truth0 = TrueCamera(o);
  const double pitch_um = o.pixel_pitch_um;
  const int n_total = o.frames * o.series;

  series::Manifest manifest;
  manifest.camera.width_px = o.width_px;
  manifest.camera.height_px = o.height_px;
  manifest.camera.pixel_pitch_um = o.pixel_pitch_um;
  manifest.camera.focal_length_mm = o.focal_length_mm * (1.0 + o.nominal_focal_error);
  manifest.camera.parity = o.parity;
  manifest.site = o.site;
  manifest.catalog.path = catalog_options.path;
  manifest.catalog.format = catalog_options.format;
  manifest.catalog.max_magnitude = catalog_options.max_magnitude;

  std::vector<SimulatedFrame> frames;
  std::vector<series::FrameSpec> exact_frames;  // exact-noise detections of rendered frames
  json truth_frames = json::array();
  for (int k = 0; k < n_total; ++k) {
    const int s = k / o.frames, i = k % o.frames;
    SimulatedFrame fr;
    fr.series = fmt::format("s{:02d}", s + 1);
    fr.id = fmt::format("{}-{:04d}", fr.series, i + 1);
    const FramePointing pointing = PointingOfFrame(o, s, i);
    fr.time = pointing.time;
    const double frac = o.frames > 1 ? double(i) / (o.frames - 1) : 0.0;
    // Temperatures: T4 on the lens follows the profile; T2, T3 lag and offset (less correlated).
    const double base = o.temperature_start_c + (o.temperature_end_c - o.temperature_start_c) * frac +
                        1.5 * s * (o.temperature_end_c != o.temperature_start_c ? 1.0 : 0.0);
    const double t4 = base + 0.05 * gauss(rng);
    fr.temperatures_c = {{"T2", base - 1.0 + 0.8 * std::sin(3.0 * frac + s) + 0.3 * gauss(rng)},
                         {"T3", 0.5 * base + 10.0 + 0.3 * gauss(rng)},
                         {"T4", t4}};
    fr.focal_length_mm = o.focal_length_mm + o.focal_slope_um_per_c * 1e-3 * (t4 - o.temperature_reference_c);
    camera::CameraModel cam = truth0;
    cam.focal_length_mm = fr.focal_length_mm;
    const astrometry::ApparentPlaces places(fr.time, o.site, std::nullopt, o.physics);
    fr.platform_angle_deg = pointing.platform_angle_deg;
    fr.cam_from_icrs = pointing.cam_from_icrs;
    // Stars in the field, brightest first (lateral colour displaces the true positions).
    struct Seen { uint32_t index; Eigen::Vector2d px; };
    std::vector<Seen> seen;
    for (const StarOnSensor& on : StarsOnSensor(cat, places, cam, fr.cam_from_icrs, o.stars_per_frame)) {
      const auto& star = cat.star(on.catalog_index);
      Eigen::Vector2d true_px = on.px;
      if (auto lc = o.lateral_colour_um.find(star.spectral_class); lc != o.lateral_colour_um.end())
        true_px += (true_px - truth0.sensor.CentrePx()) * (lc->second / pitch_um) /
                   (0.5 * std::hypot(o.width_px - 1.0, o.height_px - 1.0));  // lateral colour
      seen.push_back({on.catalog_index, true_px});
    }
    std::vector<detect::Detection> dets;
    json truth_stars = json::array();
    for (const auto& sn : seen) {
      const auto& star = cat.star(sn.index);
      SimulatedFrame::TrueStar ts;
      ts.catalog_id = star.id;
      ts.true_px = sn.px;
      ts.v_mag = star.v_mag;
      double sigma_um = o.centroid_sigma_um;
      if (o.sigma_by_magnitude) sigma_um *= std::pow(10.0, 0.2 * (star.v_mag - o.reference_magnitude));
      const double sigma_px = sigma_um / pitch_um;
      ts.measured_px = sn.px + sigma_px * Eigen::Vector2d(gauss(rng), gauss(rng));
      ts.detected = uni(rng) >= o.missed_fraction;
      if (ts.detected) {
        detect::Detection d;
        d.x_px = ts.measured_px.x();
        d.y_px = ts.measured_px.y();
        d.flux = 1e5 * std::pow(10.0, -0.4 * (star.v_mag - 6.0)) * (1.0 + 0.05 * gauss(rng));
        d.sigma_px = sigma_px;
        d.snr = sigma_px > 0 ? 0.5 * 2.0 / sigma_px : NAN;
        d.fwhm_px = 2.0;
        dets.push_back(d);
      }
      truth_stars.push_back({star.id, sn.px.x(), sn.px.y()});
      fr.stars.push_back(ts);
    }
    fr.false_detections = static_cast<int>(std::round(o.false_fraction * seen.size()));
    for (int f = 0; f < fr.false_detections; ++f) {
      detect::Detection d;
      d.x_px = uni(rng) * (o.width_px - 1);
      d.y_px = uni(rng) * (o.height_px - 1);
      d.flux = 1e5 * std::pow(10.0, -0.4 * (5.0 + 4.0 * uni(rng) - 6.0));
      d.sigma_px = o.centroid_sigma_um / pitch_um;
      dets.push_back(d);
    }
    std::shuffle(dets.begin(), dets.end(), rng);
    const json hostile = ApplyHostileSky(o.hostile, k, o.width_px, o.height_px, 1e5, &dets);  // own stream
    const std::string rel = "frames/" + fr.id + ".csv";
    if (!o.images.enabled) WriteFileAtomic(out_dir + "/" + rel, series::DetectionsCsvText(dets));
    series::FrameSpec spec;
    spec.id = fr.id;
    spec.series = fr.series;
    spec.time = fr.time;
    spec.exposure_ms = o.exposure_ms;
    spec.temperatures_c = fr.temperatures_c;
    spec.platform_angle_deg = fr.platform_angle_deg;
    // Pointing hint: the truth perturbed by a random rotation of the given size.
    Eigen::Vector3d axis(gauss(rng), gauss(rng), gauss(rng));
    axis.normalize();
    const Eigen::Quaterniond hint_q =
        QuaternionFromRotationVector(axis * o.pointing_hint_error_deg * kDegToRad) * fr.cam_from_icrs;
    spec.pointing_hint = PointingFromCamFromIcrs(hint_q);
    spec.detections_path = (std::filesystem::absolute(out_dir) / rel).lexically_normal().string();
    if (o.images.enabled) WriteFrameImage(o, fr, k, out_dir, &spec, &exact_frames);  // image instead
    manifest.frames.push_back(spec);
    truth_frames.push_back({{"id", fr.id},
                            {"series", fr.series},
                            {"time_utc", fr.time.iso},
                            {"cam_from_icrs", QuatJson(fr.cam_from_icrs)},
                            {"focal_length_mm", fr.focal_length_mm},
                            {"temperatures_c", fr.temperatures_c},
                            {"platform_angle_deg", fr.platform_angle_deg},
                            {"false_detections", fr.false_detections},
                            {"hostile", hostile},
                            {"stars_columns", {"catalog_id", "x_px", "y_px"}},
                            {"stars", truth_stars}});
    frames.push_back(std::move(fr));
  }
  const std::string abs_out = std::filesystem::absolute(out_dir).lexically_normal().string();
  json truth;
  truth["camera"] = camera::ToJson(truth0);
  truth["temperature_reference_c"] = o.temperature_reference_c;
  truth["focal_slope_um_per_c"] = o.focal_slope_um_per_c;
  truth["focal_sensor"] = "T4";
  truth["centroid_sigma_um"] = o.centroid_sigma_um;
  truth["seed"] = o.seed;
  if (o.hostile.enabled) truth["hostile_seed"] = o.hostile.seed;
  truth["frames"] = truth_frames;
  WriteFileAtomic(out_dir + "/truth.json", truth.dump(1) + "\n");
  WriteFileAtomic(out_dir + "/manifest.json", series::ManifestToJson(manifest, abs_out).dump(2) + "\n");
  if (o.images.enabled && o.images.also_detections) WriteExactDetectionsManifest(manifest, exact_frames, out_dir);
  return frames;
}

Truth ReadTruth(const std::string& path) {
  json j;
  try {
    j = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    throw InputError(path, std::string("not valid truth JSON: ") + e.what());
  }
  Truth t;
  try {
    t.camera = camera::CameraModelFromJson(j.at("camera"), path);
    t.focal_slope_um_per_c = j.value("focal_slope_um_per_c", 0.0);
    t.temperature_reference_c = j.value("temperature_reference_c", 20.0);
    for (const auto& f : j.at("frames")) {
      t.frame_ids.push_back(f.at("id").get<std::string>());
      // (a const json's operator[] does not check the index: the size is checked first)
      const auto& q = f.at("cam_from_icrs");
      const std::string key = "frames[" + std::to_string(t.cam_from_icrs.size()) + "].cam_from_icrs";
      if (!q.is_array() || q.size() != 4) throw InputError(path, key + " must be an array of 4 numbers (qw, qx, qy, qz)");
      const Eigen::Quaterniond cam_from_icrs(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
      if (!cam_from_icrs.coeffs().allFinite() || std::abs(cam_from_icrs.norm() - 1.0) > 1e-6)
        throw InputError(path, key + " is not a unit quaternion");
      t.cam_from_icrs.push_back(cam_from_icrs);
      t.focal_length_mm.push_back(f.at("focal_length_mm").get<double>());
    }
  } catch (const json::exception& e) {
    throw InputError(path, std::string("malformed truth: ") + e.what());
  }
  return t;
}

}  // namespace starcal::sim
