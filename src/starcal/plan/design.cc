#include "starcal/plan/design.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <fmt/format.h>

#include "starcal/astrometry/apparent_places.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"

namespace starcal::plan {

namespace {

constexpr int kFieldStarsCounted = 100000;  // every catalogue star on the sensor is counted

bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace

const char* ShootingModeName(ShootingModeChoice mode) {
  return mode == ShootingModeChoice::kRotation ? "rotation" : "static";
}

bool DesignOptions::IsValid(std::string* error) const {
  if (!plan.IsValid(error)) return false;
  if (start_utc.empty()) return Fail(error, "a design needs the start of the observing window (--start-utc)");
  try {
    astrometry::ParseUtc(start_utc);
  } catch (const Error& e) {
    return Fail(error, fmt::format("start time '{}': {}", start_utc, e.what()));
  }
  if (!(window_hours > 0 && window_hours <= 24 * 31)) return Fail(error, "the window must be in (0, 744] h");
  if (!(rotation_interval_s > 0 && rotation_interval_s <= 86400))
    return Fail(error, "the rotation frame interval must be in (0, 86400] s");
  if (rotation_steps_deg.empty() && static_intervals_s.empty()) return Fail(error, "no candidate series to try");
  for (double s : rotation_steps_deg)
    if (!(s > 0 && s <= 180)) return Fail(error, "rotation steps must be in (0, 180] deg");
  for (double s : static_intervals_s)
    if (!(s > 0 && s <= 86400)) return Fail(error, "static frame intervals must be in (0, 86400] s");
  if (max_frames < 2 || max_frames > 5000) return Fail(error, "the longest series must be 2 to 5000 frames");
  if (elevations_deg.empty() || declinations_deg.empty()) return Fail(error, "no sky field to try");
  for (double e : elevations_deg)
    if (!(e > 0 && e <= 90)) return Fail(error, "field elevations must be in (0, 90] deg");
  for (double d : declinations_deg)
    if (!(d >= -90 && d <= 90)) return Fail(error, "field declinations must be in [-90, 90] deg");
  if (!(azimuth_step_deg > 0 && azimuth_step_deg <= 360)) return Fail(error, "the azimuth step must be in (0, 360] deg");
  if (!(ra_step_deg > 0 && ra_step_deg <= 360)) return Fail(error, "the RA step must be in (0, 360] deg");
  return true;
}

sim::SimulationOptions CandidateSeries(const series::Manifest& m, const FieldCandidate& field,
                                       const DesignOptions& options, ShootingModeChoice mode, double step_or_interval,
                                       int frames) {
  const camera::CameraModel nominal = NominalCamera(m);
  sim::SimulationOptions o;
  o.width_px = nominal.sensor.width_px;
  o.height_px = nominal.sensor.height_px;
  o.pixel_pitch_um = nominal.sensor.pixel_pitch_um;
  o.focal_length_mm = nominal.focal_length_mm;
  o.principal_point_offset_um = Eigen::Vector2d::Zero();
  o.distortion = "none";
  o.frames = frames;
  o.series = 1;
  o.start_utc = options.start_utc;
  o.site = m.site;
  o.azimuth_deg = field.azimuth_deg;
  o.elevation_deg = field.elevation_deg;
  o.ra_deg = field.ra_deg;
  o.dec_deg = field.dec_deg;
  o.roll_deg = 0;
  o.stars_per_frame = options.plan.stars_per_frame;
  o.max_magnitude = m.catalog.max_magnitude;
  o.physics = options.plan.physics;
  if (mode == ShootingModeChoice::kRotation) {
    o.mode = sim::ShootingMode::kRotation;
    o.rotation_step_deg = step_or_interval;
    o.frame_interval_s = options.rotation_interval_s;
  } else {
    o.mode = sim::ShootingMode::kStatic;
    o.rotation_step_deg = 0;
    o.frame_interval_s = step_or_interval;
  }
  return o;
}

series::Manifest PlannedManifest(const series::Manifest& m, const sim::SimulationOptions& o) {
  series::Manifest out;
  out.path = m.path;
  out.folder = m.folder;
  out.camera = m.camera;
  out.site = m.site;
  out.velocity_km_s = m.velocity_km_s;
  out.catalog = m.catalog;
  for (int i = 0; i < o.frames; ++i) {
    const sim::FramePointing p = sim::PointingOfFrame(o, 0, i);
    series::FrameSpec f;
    f.series = "s01";
    f.id = fmt::format("s01-{:04d}", i + 1);
    f.time = p.time;
    f.exposure_ms = o.exposure_ms;
    if (o.mode == sim::ShootingMode::kRotation) f.platform_angle_deg = p.platform_angle_deg;
    f.pointing_hint = PointingFromCamFromIcrs(p.cam_from_icrs);
    f.pointing_hint_has_roll = true;
    f.velocity_km_s = m.velocity_km_s;
    out.frames.push_back(std::move(f));
  }
  return out;
}

namespace {

// The fields tried: ground, az/el of a fixed mount at the window's start; space, RA/Dec. Counts
// the catalogue stars each sees; best first (see MakeDesign for the choice).
std::vector<FieldCandidate> TryFields(const series::Manifest& m, const catalog::Catalog& cat,
                                      const DesignOptions& options) {
  const camera::CameraModel nominal = NominalCamera(m);
  std::vector<FieldCandidate> fields;
  auto add = [&](FieldCandidate f) {
    const sim::SimulationOptions o = CandidateSeries(m, f, options, ShootingModeChoice::kStatic, 1.0, 1);
    const sim::FramePointing p = sim::PointingOfFrame(o, 0, 0);
    const astrometry::ApparentPlaces places(p.time, m.site, m.site ? std::nullopt : m.velocity_km_s,
                                            options.plan.physics);
    f.stars = static_cast<int>(sim::StarsOnSensor(cat, places, nominal, p.cam_from_icrs, kFieldStarsCounted).size());
    const Pointing b = PointingFromCamFromIcrs(p.cam_from_icrs);
    f.ra_deg = b.ra_rad * kRadToDeg;
    f.dec_deg = b.dec_rad * kRadToDeg;
    fields.push_back(f);
  };
  // A grid of fields: ground, elevation x azimuth of the mount; space, declination x RA. The
  // zenith (or a pole) has one field.
  const std::vector<double>& heights = m.site ? options.elevations_deg : options.declinations_deg;
  const double around_step_deg = m.site ? options.azimuth_step_deg : options.ra_step_deg;
  for (double height : heights)
    for (double around = 0; around < 360 - 1e-9; around += around_step_deg) {
      FieldCandidate f;
      (m.site ? f.elevation_deg : f.dec_deg) = height;
      (m.site ? f.azimuth_deg : f.ra_deg) = around;
      add(f);
      if (std::abs(height) >= 90 - 1e-9) break;
    }
  // Every field with the frame's N stars serves the plan equally (it uses the N brightest); of
  // those, the highest elevation (least refraction and extinction), then the most stars.
  const int wanted = options.plan.stars_per_frame;
  std::stable_sort(fields.begin(), fields.end(), [wanted](const FieldCandidate& a, const FieldCandidate& b) {
    const bool fa = a.stars >= wanted, fb = b.stars >= wanted;
    if (fa != fb) return fa;
    if (fa && a.elevation_deg != b.elevation_deg) return a.elevation_deg > b.elevation_deg;
    return a.stars > b.stars;
  });
  return fields;
}

// The plan of one candidate series: frames needed in order, the accuracy there (or with all).
SeriesCandidate JudgeCandidate(const series::Manifest& m, const catalog::Catalog& cat, const FieldCandidate& field,
                               const DesignOptions& options, ShootingModeChoice mode, double step_or_interval,
                               int frames) {
  SeriesCandidate c;
  c.mode = mode;
  c.frames = frames;
  const sim::SimulationOptions o = CandidateSeries(m, field, options, mode, step_or_interval, frames);
  if (mode == ShootingModeChoice::kRotation) c.rotation_step_deg = step_or_interval;
  c.frame_interval_s = o.frame_interval_s;
  const std::vector<calibrate::CalibrationFrame> planned = PredictFrames(PlannedManifest(m, o), cat, options.plan);
  const camera::CameraModel nominal = NominalCamera(m);
  const FieldFillInOrder fill = CumulativeFieldFill(planned, nominal.sensor, options.plan);
  c.frames_needed = fill.frames_needed;
  const int used = c.frames_needed > 0 ? c.frames_needed : frames;
  c.field_fill = fill.cumulative_field_fill.empty() ? 0.0 : fill.cumulative_field_fill[used - 1];
  c.duration_s = (used - 1) * c.frame_interval_s;
  try {
    c.predicted = PredictAccuracy(planned, used, nominal, options.plan);
  } catch (const SolveError&) {  // too few stars: not determined
    c.predicted.frames = used;
  }
  return c;
}

// Ordering of candidates of one mode: reaching the targets first, then the shortest time to
// reach them, the fewest frames, the smallest expected mapping error; never reaching them: the
// fullest field.
bool Better(const SeriesCandidate& a, const SeriesCandidate& b) {
  const bool ra = a.frames_needed > 0 && a.predicted.determined, rb = b.frames_needed > 0 && b.predicted.determined;
  if (ra != rb) return ra;
  if (!ra) return a.field_fill > b.field_fill;
  return std::make_tuple(a.duration_s, a.frames_needed, a.predicted.mapping_error_rms_um) <
         std::make_tuple(b.duration_s, b.frames_needed, b.predicted.mapping_error_rms_um);
}

std::string Describe(const SeriesCandidate& c) {
  const std::string what = c.mode == ShootingModeChoice::kRotation
                               ? fmt::format("rotation in {:g} deg steps", c.rotation_step_deg)
                               : fmt::format("static every {:g} s", c.frame_interval_s);
  if (c.frames_needed < 0) return fmt::format("{} never reaches them (K_f {:.3f} after {} frames)", what, c.field_fill, c.frames);
  return fmt::format("{} reaches them in {} frames ({:.0f} s; mapping error {:.4f} um RMS)", what, c.frames_needed,
                     c.duration_s, c.predicted.mapping_error_rms_um);
}

}  // namespace

Design MakeDesign(const series::Manifest& m, const catalog::Catalog& cat, const DesignOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("plan --design: " + why);
  NominalCamera(m);  // the focal length is required: refused before any work
  Design d;
  d.fields = TryFields(m, cat, options);
  d.field = d.fields.front();
  if (d.field.stars < 6)
    throw InputError(m.catalog.path, fmt::format("no field of the sky shows 6 catalogue stars to V {:g} on this camera",
                                                 m.catalog.max_magnitude));
  const double window_s = options.window_hours * 3600.0;
  for (double step : options.rotation_steps_deg) {
    int frames = std::min(options.max_frames, static_cast<int>(std::ceil(360.0 / step - 1e-9)));
    frames = std::min(frames, static_cast<int>(std::floor(window_s / options.rotation_interval_s)) + 1);
    if (frames < 2) continue;
    d.candidates.push_back(JudgeCandidate(m, cat, d.field, options, ShootingModeChoice::kRotation, step, frames));
  }
  for (double interval : options.static_intervals_s) {
    const int frames = std::min(options.max_frames, static_cast<int>(std::floor(window_s / interval)) + 1);
    if (frames < 2) continue;
    d.candidates.push_back(JudgeCandidate(m, cat, d.field, options, ShootingModeChoice::kStatic, interval, frames));
  }
  for (int i = 0; i < static_cast<int>(d.candidates.size()); ++i) {
    int& best = d.candidates[i].mode == ShootingModeChoice::kRotation ? d.best_rotation : d.best_static;
    if (best < 0 || Better(d.candidates[i], d.candidates[best])) best = i;
  }
  if (d.best_rotation < 0 && d.best_static < 0)
    throw OptionsError("plan --design: the window is too short for two frames of any candidate series");
  const std::string targets =
      fmt::format("K_f {:g} and {} points", options.plan.target_fill, options.plan.min_points);
  int chosen;
  if (d.best_rotation < 0 || d.best_static < 0) {
    chosen = d.best_rotation >= 0 ? d.best_rotation : d.best_static;
    d.reason = fmt::format("only {} series fit the window: {}", ShootingModeName(d.candidates[chosen].mode),
                           Describe(d.candidates[chosen]));
  } else {
    const SeriesCandidate& r = d.candidates[d.best_rotation];
    const SeriesCandidate& s = d.candidates[d.best_static];
    chosen = Better(s, r) ? d.best_static : d.best_rotation;
    d.reason = fmt::format("for {}: {}; {}", targets, Describe(r), Describe(s));
  }
  d.recommended_mode = d.candidates[chosen].mode;
  const SeriesCandidate& c = d.candidates[chosen];
  d.manifest = PlannedManifest(
      m, CandidateSeries(m, d.field, options, c.mode,
                         c.mode == ShootingModeChoice::kRotation ? c.rotation_step_deg : c.frame_interval_s, c.frames));
  return d;
}

}  // namespace starcal::plan
