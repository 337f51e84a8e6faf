// starcal plan --design: the proposed pointings against analytic truth (a rotation platform
// keeps the boresight and steps the roll; a static camera in space sees the sky turn at the
// sidereal rate), the field's star count against a brute-force count over the whole catalogue,
// the paper's conclusion that a rotation series fills the field in far fewer frames than a
// static one, and the written planned manifest giving the same plan when read back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "starcal/astrometry/apparent_places.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/plan/design.h"
#include "starcal/plan/plan_json.h"

namespace starcal::plan {
namespace {

namespace fs = std::filesystem;

const catalog::Catalog& Catalogue() {
  static const catalog::Catalog catalogue = catalog::Catalog::Load(catalog::CatalogOptions());
  return catalogue;
}

// The OG-VT camera in space (no site) or at the paper's site; no frames.
series::Manifest DesignManifest(bool ground) {
  std::string text = R"({"camera": {"width_px": 5120, "height_px": 3840, "pixel_pitch_um": 6.4,
      "focal_length_mm": 125.0}, "catalog": {"max_magnitude": 9.0})";
  if (ground)
    text += R"(, "site": {"latitude_deg": 55.7, "longitude_deg": 37.6, "height_m": 200, "pressure_hpa": 990,
        "temperature_c": 20, "relative_humidity": 0.5, "wavelength_um": 0.65})";
  text += "}";
  return series::ParseManifest(text, "design.json", "/tmp", series::ManifestOptions{false, series::FrameData::kDesign});
}

DesignOptions SmallDesign() {
  DesignOptions o;
  o.start_utc = "2016-07-02T21:00:00Z";
  o.window_hours = 1.0;
  o.plan.stars_per_frame = 150;
  o.rotation_steps_deg = {10, 30};
  o.static_intervals_s = {8, 60};
  o.declinations_deg = {-30, 30};
  o.ra_step_deg = 90;
  return o;
}

double AngleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

Eigen::Vector3d BoresightIcrs(const Pointing& p) {
  return CamFromIcrsFromPointing(p).conjugate() * Eigen::Vector3d::UnitZ();
}

TEST(DesignManifest, DesignManifestsGiveNoFrames) {
  EXPECT_TRUE(DesignManifest(false).frames.empty());
  const std::string with_frames = R"({"camera": {"width_px": 64, "height_px": 48, "pixel_pitch_um": 6.4,
      "focal_length_mm": 25.0}, "frames": [{"id": "a", "time_utc": "2016-07-02T21:00:00Z"}]})";
  EXPECT_THROW(series::ParseManifest(with_frames, "m.json", "/tmp", series::ManifestOptions{false, series::FrameData::kDesign}),
               InputError);
  // Outside a design, a manifest without frames is still refused.
  EXPECT_THROW(series::ParseManifest(R"({"camera": {"width_px": 64, "height_px": 48, "pixel_pitch_um": 6.4}})", "m.json",
                                     "/tmp", series::ManifestOptions{false, series::FrameData::kPlanned}),
               InputError);
}

TEST(DesignOptions, NonsenseIsRefusedWithAReason) {
  std::string why;
  DesignOptions o = SmallDesign();
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.start_utc.clear();
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--start-utc"), std::string::npos);
  o = SmallDesign();
  o.start_utc = "yesterday";
  EXPECT_FALSE(o.IsValid(&why));
  o = SmallDesign();
  o.rotation_steps_deg = {0};
  EXPECT_FALSE(o.IsValid(&why));
  o = SmallDesign();
  o.window_hours = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(MakeDesign(DesignManifest(false), Catalogue(), o), OptionsError);
}

TEST(DesignPointings, RotationKeepsTheBoresightAndStepsTheRollStaticTurnsAtTheSiderealRate) {
  const series::Manifest m = DesignManifest(false);
  const DesignOptions options = SmallDesign();
  FieldCandidate field;
  field.ra_deg = 280;
  field.dec_deg = 40;
  const series::Manifest rot =
      PlannedManifest(m, CandidateSeries(m, field, options, ShootingModeChoice::kRotation, 10.0, 40));
  ASSERT_EQ(rot.frames.size(), 40u);
  const Eigen::Vector3d b0 = BoresightIcrs(*rot.frames[0].pointing_hint);
  const double roll_sense =
      std::remainder(rot.frames[1].pointing_hint->roll_rad - rot.frames[0].pointing_hint->roll_rad, 2 * M_PI) > 0 ? 1 : -1;
  for (size_t i = 0; i < rot.frames.size(); ++i) {
    EXPECT_LT(AngleBetweenDeg(BoresightIcrs(*rot.frames[i].pointing_hint), b0), 1e-9);
    // The platform turns the camera about +Z: the roll changes by the step per frame (mod 360),
    // always in the same sense.
    const double droll = (rot.frames[i].pointing_hint->roll_rad - rot.frames[0].pointing_hint->roll_rad) * kRadToDeg;
    EXPECT_NEAR(std::remainder(droll - roll_sense * 10.0 * i, 360.0), 0.0, 1e-7) << i;
    EXPECT_NEAR(*rot.frames[i].platform_angle_deg, std::fmod(10.0 * i, 360.0), 1e-9);
    EXPECT_NEAR(astrometry::SecondsBetween(rot.frames[0].time, rot.frames[i].time), 8.0 * i, 1e-6);
  }
  // Static in space: the sky turns about the celestial pole at the sidereal rate, so the
  // boresight at Dec 40 moves along its parallel by 15.04107 arcsec/s of RA.
  const series::Manifest st = PlannedManifest(m, CandidateSeries(m, field, options, ShootingModeChoice::kStatic, 60.0, 11));
  for (size_t i = 0; i < st.frames.size(); ++i) {
    const Pointing& p = *st.frames[i].pointing_hint;
    EXPECT_NEAR(p.dec_rad * kRadToDeg, 40.0, 1e-9);
    const double dra_arcsec = std::remainder((p.ra_rad * kRadToDeg - 280.0), 360.0) * 3600.0;
    EXPECT_NEAR(std::abs(dra_arcsec), 15.041067 * 60.0 * i, 1e-3 * i + 1e-6) << i;
    EXPECT_FALSE(st.frames[i].platform_angle_deg.has_value());
  }
}

TEST(DesignFields, StarCountEqualsABruteForceCountOverTheCatalogue) {
  const series::Manifest m = DesignManifest(false);
  const DesignOptions options = SmallDesign();
  const Design d = MakeDesign(m, Catalogue(), options);
  ASSERT_EQ(d.fields.size(), 8u);  // 2 declinations x 4 RAs
  // Brute force: every catalogue star's apparent direction through the nominal pinhole camera.
  const camera::CameraModel nominal = NominalCamera(m);
  const astrometry::ApparentPlaces places(astrometry::ParseUtc(options.start_utc), std::nullopt, std::nullopt,
                                          options.plan.physics);
  for (const FieldCandidate& f : d.fields) {
    const Eigen::Quaterniond q = CamFromIcrsFromPointing(
        {f.ra_deg * kDegToRad, f.dec_deg * kDegToRad, 0.0});
    int count = 0;
    for (size_t k = 0; k < Catalogue().size(); ++k) {
      const Eigen::Vector3d dir = q * places.DirectionIcrs(Catalogue().star(k));
      if (dir.z() <= 0) continue;
      const std::optional<Eigen::Vector2d> on = nominal.PixelFromDirection(dir);
      if (!on) continue;
      const Eigen::Vector2d& px = *on;
      if (px.x() >= 2 && px.y() >= 2 && px.x() <= nominal.sensor.width_px - 3.0 &&
          px.y() <= nominal.sensor.height_px - 3.0)
        ++count;
    }
    EXPECT_NEAR(f.stars, count, 2) << f.ra_deg << " " << f.dec_deg;  // edge stars within 1 px of the margin
  }
  // The chosen field shows the frame's stars.
  EXPECT_GE(d.field.stars, options.plan.stars_per_frame);
}

TEST(Design, RotationFillsTheFieldInFarFewerFramesThanStaticAndTheManifestReplans) {
  const series::Manifest m = DesignManifest(true);
  DesignOptions options = SmallDesign();
  options.elevations_deg = {60};
  options.azimuth_step_deg = 90;
  const Design d = MakeDesign(m, Catalogue(), options);
  const SeriesCandidate* rot10 = nullptr;
  const SeriesCandidate* static8 = nullptr;
  for (const auto& c : d.candidates) {
    if (c.mode == ShootingModeChoice::kRotation && c.rotation_step_deg == 10) rot10 = &c;
    if (c.mode == ShootingModeChoice::kStatic && c.frame_interval_s == 8) static8 = &c;
  }
  ASSERT_TRUE(rot10 && static8);
  // The paper: on the rotation platform (10 deg step) the field fills within one turn; a static
  // camera needs the sky to drift across the whole sensor.
  ASSERT_GT(rot10->frames_needed, 0);
  EXPECT_LE(rot10->frames_needed, 36);
  EXPECT_GE(rot10->field_fill, options.plan.target_fill);
  ASSERT_GT(static8->frames_needed, 0);
  EXPECT_GT(static8->frames_needed, 3 * rot10->frames_needed);
  EXPECT_EQ(d.recommended_mode, ShootingModeChoice::kRotation);
  ASSERT_GE(d.best_rotation, 0);
  // The recommended manifest, written and read back as a planned manifest, gives the plan of
  // the chosen candidate: the same frames needed and the same predicted accuracy.
  const fs::path dir = fs::temp_directory_path() / ("starcal_design_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "planned_manifest.json").string();
  std::ofstream(path) << series::ManifestToJson(d.manifest, dir.string()).dump(1);
  const series::Manifest back = series::ReadManifest(path, series::ManifestOptions{false, series::FrameData::kPlanned});
  fs::remove_all(dir);
  ASSERT_EQ(back.frames.size(), d.manifest.frames.size());
  const SeriesCandidate& best = d.candidates[d.best_rotation];
  const std::vector<calibrate::CalibrationFrame> frames = PredictFrames(back, Catalogue(), options.plan);
  const FieldFillInOrder fill = CumulativeFieldFill(frames, NominalCamera(back).sensor, options.plan);
  EXPECT_EQ(fill.frames_needed, best.frames_needed);
  const PredictedAccuracy again = PredictAccuracy(frames, best.frames_needed, NominalCamera(back), options.plan);
  EXPECT_NEAR(again.mapping_error_rms_um, best.predicted.mapping_error_rms_um, 1e-3 * best.predicted.mapping_error_rms_um);
  EXPECT_NEAR(again.principal_point_sigma_um.x(), best.predicted.principal_point_sigma_um.x(),
              1e-3 * best.predicted.principal_point_sigma_um.x());
  const nlohmann::json j = DesignToJson(d, options);
  EXPECT_EQ(j["recommended"]["mode"], "rotation");
  EXPECT_EQ(j["candidates"].size(), d.candidates.size());
}

}  // namespace
}  // namespace starcal::plan
