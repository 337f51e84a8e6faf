// Refraction and pixel-phase estimated by the joint fit, against simulation truth.
//
// Ground frames of a 1024 x 768, 6.9 um, 35.3 mm camera (the tetra3 frames' geometry) at 40 and
// 60 deg elevation, azimuths +-45 and +-135 deg, one shared zenith. The truth refraction uses
// ERFA's constants (eraRefco) and an exact rotation of each star away from the zenith by
// A tan(z) + B tan^3(z) of its observed zenith distance (not the solver's first-order formula).
// The solver gets the unrefracted directions and no site, as for the real frames.
#include <erfa.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/calibration_io.h"
#include "starcal/calibrate/ground_models.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/refraction_model.h"
#include "starcal/calibrate/refraction_search.h"
#include "starcal/camera/camera_model.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/holdout.h"

namespace starcal::calibrate {
namespace {

constexpr double kSigmaPx = 0.1;

struct GroundSeries {
  camera::CameraModel truth;
  std::vector<CalibrationFrame> frames;
  std::vector<Eigen::Quaterniond> true_attitudes;
  Eigen::Vector3d zenith_icrs;
  double a_rad = 0, b_rad = 0;
};

Eigen::Vector3d UnitRaDec(double ra_deg, double dec_deg) {
  return UnitVectorFromRaDec(ra_deg * kDegToRad, dec_deg * kDegToRad);
}

// The catalogue (vacuum) direction of a star observed at d_observed: turned away from the
// zenith by the refraction of its observed zenith distance (ERFA's convention).
Eigen::Vector3d Unrefract(const Eigen::Vector3d& d_observed, const Eigen::Vector3d& zenith, double a, double b) {
  const double zeta = std::acos(zenith.dot(d_observed));
  const double t = std::tan(zeta);
  const Eigen::Vector3d axis = zenith.cross(d_observed).normalized();  // +angle moves away from z
  return Eigen::AngleAxisd(a * t + b * t * t * t, axis) * d_observed;
}

// pixel_phase_px: true S-curve amplitude (measured = x with x + a sin(2 pi phi(x)) = true).
// sigma_px: centroid noise per axis.
GroundSeries MakeGroundSeries(uint64_t seed, int stars_per_frame, double pixel_phase_px = 0.0,
                              double sigma_px = kSigmaPx) {
  GroundSeries s;
  const camera::SensorGeometry sensor{1024, 768, 6.9};
  s.truth = camera::CameraModel::BrownConrady(sensor, 35.3, {0.06, 0.04}, {-2.0e-4, 0.0, 0.0, 0.0, 0.0});
  s.zenith_icrs = UnitRaDec(266.0, 50.2);
  eraRefco(850.0, 10.0, 0.6, 0.65, &s.a_rad, &s.b_rad);  // ~1500 m, 10 C
  // Local east / north at the zenith (north towards the celestial pole).
  const Eigen::Vector3d north = (Eigen::Vector3d::UnitZ() - s.zenith_icrs.z() * s.zenith_icrs).normalized();
  const Eigen::Vector3d east = north.cross(s.zenith_icrs);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> ux(0, 1023), uy(0, 767);
  int id = 0;
  for (double el_deg : {40.0, 60.0})
    for (double az_deg : {-135.0, -45.0, 45.0, 135.0}) {
      const double el = el_deg * kDegToRad, az = az_deg * kDegToRad;
      const Eigen::Vector3d b = std::cos(el) * (std::cos(az) * north + std::sin(az) * east) + std::sin(el) * s.zenith_icrs;
      // Rows level with the horizon (image down = towards the horizon), a small roll error.
      const Eigen::Vector3d up = (s.zenith_icrs - s.zenith_icrs.dot(b) * b).normalized();
      Eigen::Matrix3d icrs_from_cam;
      icrs_from_cam.col(1) = -up;
      icrs_from_cam.col(2) = b;
      icrs_from_cam.col(0) = icrs_from_cam.col(1).cross(b);
      const Eigen::Quaterniond level(icrs_from_cam.transpose());
      const Eigen::Quaterniond q =
          (Eigen::Quaterniond(Eigen::AngleAxisd(2.0 * kDegToRad * n(rng), Eigen::Vector3d::UnitZ())) * level).normalized();
      CalibrationFrame f;
      f.frame_id = "el" + std::to_string(static_cast<int>(el_deg)) + "_az" + std::to_string(static_cast<int>(az_deg));
      f.series = "ground";
      f.cam_from_icrs = QuaternionFromRotationVector(Eigen::Vector3d(n(rng), n(rng), n(rng)) * 5e-5) * q;
      for (int j = 0; j < stars_per_frame; ++j) {
        const Eigen::Vector2d px(ux(rng), uy(rng));
        identify::StarObservation o;
        const Eigen::Vector3d observed = q.inverse() * s.truth.DirectionFromPixel(px);
        o.direction_icrs = Unrefract(observed, s.zenith_icrs, s.a_rad, s.b_rad).normalized();
        Eigen::Vector2d measured = px;
        if (pixel_phase_px != 0.0)
          for (int axis = 0; axis < 2; ++axis) {
            double x = px[axis];  // Newton on x + a sin(2 pi (x - round(x))) = true
            for (int it = 0; it < 20; ++it) {
              const double ph = 2.0 * kPi * (x - std::round(x));
              x -= (x + pixel_phase_px * std::sin(ph) - px[axis]) / (1.0 + 2.0 * kPi * pixel_phase_px * std::cos(ph));
            }
            measured[axis] = x;
          }
        o.measured_px = measured + sigma_px * Eigen::Vector2d(n(rng), n(rng));
        o.sigma_px = sigma_px;
        o.catalog_id = static_cast<uint32_t>(++id);
        f.stars.push_back(o);
      }
      s.frames.push_back(f);
      s.true_attitudes.push_back(q);
    }
  return s;
}

JointOptions Options(bool refraction, int pixel_phase = 0) {
  JointOptions o;
  o.distortion_degree = 3;
  o.refraction.estimate = refraction;
  o.pixel_phase_harmonics = pixel_phase;
  return o;
}

TEST(RefractionEstimate, AnalyticJacobiansMatchNumericalDerivatives) {
  const Eigen::Vector3d d = UnitRaDec(250.0, 20.0);
  const Eigen::Vector3d z = UnitRaDec(266.0, 50.2);
  const double a = 60 * kArcsecToRad, b = -0.07 * kArcsecToRad;
  Eigen::Vector3d r;
  Eigen::Matrix3d dz;
  Eigen::Vector3d da, db;
  ASSERT_TRUE(RefractedDirection(d, z, a, b, &r, &dz, &da, &db));
  // The lift is A tan(zeta) + B tan^3(zeta) to first order: the angle between d and d'.
  const double t = std::tan(std::acos(z.dot(d)));
  EXPECT_NEAR(std::acos(std::clamp(r.normalized().dot(d), -1.0, 1.0)), a * t + b * t * t * t, 1e-9);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d zp = z, zm = z, rp, rm;
    zp[i] += h;
    zm[i] -= h;
    RefractedDirection(d, zp, a, b, &rp);
    RefractedDirection(d, zm, a, b, &rm);
    EXPECT_LT(((rp - rm) / (2 * h) - dz.col(i)).norm(), 1e-8) << "zenith component " << i;
  }
  Eigen::Vector3d rp, rm;
  RefractedDirection(d, z, a + h, b, &rp);
  RefractedDirection(d, z, a - h, b, &rm);
  EXPECT_LT(((rp - rm) / (2 * h) - da).norm(), 1e-8);
  RefractedDirection(d, z, a, b + h, &rp);
  RefractedDirection(d, z, a, b - h, &rm);
  EXPECT_LT(((rp - rm) / (2 * h) - db).norm(), 1e-8);
}

TEST(RefractionEstimate, RecoversZenithAndConstantBlindFromGroundFrames) {
  const GroundSeries s = MakeGroundSeries(7, 100);
  const double f0 = 35.0;  // nominal
  const CalibrationResult with = CalibrateJoint(s.frames, s.truth.sensor, f0, Options(true));
  const CalibrationResult without = CalibrateJoint(s.frames, s.truth.sensor, f0, Options(false));
  ASSERT_TRUE(with.refraction.estimated);
  EXPECT_FALSE(without.refraction.estimated);
  const double zenith_error_rad = std::acos(std::clamp(with.refraction.zenith_icrs.dot(s.zenith_icrs), -1.0, 1.0));
  std::printf("A true %.2f\", estimated %.2f +- %.2f\"; zenith error %.3f deg (1-sigma %.3f deg)\n",
              s.a_rad * kRadToArcsec, with.refraction.a_rad * kRadToArcsec, with.refraction.sigma_a_rad * kRadToArcsec,
              zenith_error_rad * kRadToDeg, with.refraction.sigma_zenith_rad * kRadToDeg);
  // Found without any hint: within 4 sigma of the truth (a 2-D error: 4 sigma per axis).
  EXPECT_LT(zenith_error_rad, 4.0 * std::sqrt(2.0) * with.refraction.sigma_zenith_rad);
  EXPECT_LT(zenith_error_rad, 5.0 * kDegToRad);
  EXPECT_LT(std::abs(with.refraction.a_rad - s.a_rad), 4.0 * with.refraction.sigma_a_rad);
  EXPECT_LT(with.refraction.sigma_a_rad, 0.2 * s.a_rad);
  // The camera: mapping error against the truth, with and without the refraction model.
  const TruthComparison cw = CompareWithTruth(with, s.truth, s.true_attitudes, 3);
  const TruthComparison cn = CompareWithTruth(without, s.truth, s.true_attitudes, 3);
  std::printf("mapping error RMS: %.4f um with the refraction estimate, %.4f um without; f error %+.2f / %+.2f um\n",
              cw.mapping_rms_um, cn.mapping_rms_um, cw.f_error_um, cn.f_error_um);
  EXPECT_LT(cw.mapping_rms_um, 0.5 * cn.mapping_rms_um);
  EXPECT_LT(std::abs(cw.f_error_um), 0.5 * std::abs(cn.f_error_um));
  // Residuals at the noise with the model (per axis, sigma sqrt(1 - p/n)), above it without.
  const double pitch = s.truth.sensor.pixel_pitch_um;
  EXPECT_NEAR(with.fit.residual_rms_um / pitch, kSigmaPx, 0.05 * kSigmaPx);
  EXPECT_GT(without.fit.residual_rms_um, with.fit.residual_rms_um);
}

TEST(RefractionEstimate, HoldoutAppliesTheFoldsEstimateToTheHeldOutFrame) {
  const GroundSeries s = MakeGroundSeries(11, 100);
  auto calibrator = [&](bool refraction) {
    return [&s, refraction](const std::vector<CalibrationFrame>& fr) {
      return CalibrateJoint(fr, s.truth.sensor, 35.0, Options(refraction));
    };
  };
  const pipeline::HoldoutSummary with = pipeline::RunHoldout(s.frames, calibrator(true));
  const pipeline::HoldoutSummary without = pipeline::RunHoldout(s.frames, calibrator(false));
  ASSERT_EQ(with.folds_ok, 8);
  ASSERT_EQ(without.folds_ok, 8);
  for (const auto& f : with.folds) EXPECT_TRUE(f.refraction.estimated) << f.frame_id;
  std::printf("pooled held-out RMS %.4f px with the refraction estimate, %.4f px without; f spread %.3f / %.3f px\n",
              with.heldout_rms_px, without.heldout_rms_px, with.f_spread_px, without.f_spread_px);
  // With the model the held-out frame's residual is the noise less its 3 attitude angles.
  const double expected = kSigmaPx * std::sqrt((2.0 * 100 - 3) / (2.0 * 100));
  EXPECT_NEAR(with.heldout_rms_px, expected, 0.06 * expected);
  EXPECT_GT(without.heldout_rms_px, with.heldout_rms_px);
}

TEST(PixelPhase, RecoversTheSCurveAndRemovesItsResiduals) {
  // Low noise: the basis is evaluated at the noisy measured phase, which dilutes the estimate
  // by exp(-(2 pi sigma)^2 / 2) (0.82 at 0.1 px, 0.99 at 0.02 px).
  const double amplitude_px = 0.07, sigma_px = 0.02;
  const GroundSeries s = MakeGroundSeries(5, 100, amplitude_px, sigma_px);
  const CalibrationResult with = CalibrateJoint(s.frames, s.truth.sensor, 35.0, Options(true, 2));
  const CalibrationResult without = CalibrateJoint(s.frames, s.truth.sensor, 35.0, Options(true, 0));
  ASSERT_TRUE(with.pixel_phase.estimated);
  ASSERT_EQ(with.pixel_phase.x_sin_px.size(), 2u);
  std::printf("pixel phase: x %.4f +- %.4f, %.4f px; y %.4f +- %.4f, %.4f px (true %.3f, 0)\n",
              with.pixel_phase.x_sin_px[0], with.pixel_phase.x_sigma_px[0], with.pixel_phase.x_sin_px[1],
              with.pixel_phase.y_sin_px[0], with.pixel_phase.y_sigma_px[0], with.pixel_phase.y_sin_px[1], amplitude_px);
  for (const auto* c : {&with.pixel_phase.x_sin_px, &with.pixel_phase.y_sin_px}) {
    EXPECT_NEAR((*c)[0], amplitude_px, 4.0 * with.pixel_phase.x_sigma_px[0]);
    EXPECT_NEAR((*c)[1], 0.0, 4.0 * with.pixel_phase.x_sigma_px[1]);
  }
  EXPECT_LT(with.pixel_phase.x_sigma_px[0], 0.005);
  const double pitch = s.truth.sensor.pixel_pitch_um;
  // Residuals near the noise (the basis at the noisy phase adds ~2 pi a sigma / sqrt 2 and more;
  // measured: 1.00 sigma at a = 0 and 0.03 px, 1.16 sigma at 0.07 px), far above it without.
  EXPECT_LT(with.fit.residual_rms_um / pitch, 1.2 * sigma_px);
  EXPECT_GT(with.fit.residual_rms_um / pitch, 0.95 * sigma_px);
  EXPECT_GT(without.fit.residual_rms_um, 2.0 * with.fit.residual_rms_um);
  // The correction maps a measured centroid back to the true one.
  const Eigen::Vector2d truth_px(100.3, 200.8);
  PixelPhaseCorrection p;
  p.estimated = true;
  p.x_sin_px = {amplitude_px};
  p.y_sin_px = {amplitude_px};
  const Eigen::Vector2d corrected = p.CorrectPx(truth_px);
  EXPECT_NEAR(corrected.x(), 100.3 + amplitude_px * std::sin(2 * kPi * 0.3), 1e-12);
  EXPECT_NEAR(corrected.y(), 200.8 + amplitude_px * std::sin(2 * kPi * -0.2), 1e-12);
}

TEST(GroundModels, ReadBackFromCalibrationJsonTheyFitAFrameOfTheSameNight) {
  // Calibrate with both ground models, write calibration.json, read the models back.
  const double amplitude_px = 0.07, sigma_px = 0.02;
  const GroundSeries s = MakeGroundSeries(5, 100, amplitude_px, sigma_px);
  const CalibrationResult cal = CalibrateJoint(s.frames, s.truth.sensor, 35.0, Options(true, 1));
  ASSERT_TRUE(cal.refraction.estimated && cal.pixel_phase.estimated);
  const nlohmann::json written = nlohmann::json::parse(CalibrationJson(cal, s.frames, nlohmann::json::object()).dump());
  const GroundModels read = GroundModelsFromJson(written, "calibration.json");
  ASSERT_TRUE(read.refraction.estimated && read.pixel_phase.estimated);
  EXPECT_LT((read.refraction.zenith_icrs - cal.refraction.zenith_icrs).norm(), 1e-13);
  EXPECT_NEAR(read.refraction.a_rad, cal.refraction.a_rad, 1e-15);
  EXPECT_NEAR(read.refraction.sigma_a_rad, cal.refraction.sigma_a_rad, 1e-15);
  EXPECT_EQ(read.pixel_phase.x_sin_px, cal.pixel_phase.x_sin_px);
  EXPECT_EQ(read.pixel_phase.y_sin_px, cal.pixel_phase.y_sin_px);
  EXPECT_EQ(read.pixel_phase.y_sigma_px, cal.pixel_phase.y_sigma_px);
  // No blocks, no models.
  nlohmann::json bare = written;
  bare.erase("refraction");
  bare.erase("pixel_phase");
  const GroundModels none = GroundModelsFromJson(bare, "bare.json");
  EXPECT_FALSE(none.refraction.estimated || none.pixel_phase.estimated);

  // Another frame of the same night and camera (its own star noise), fitted with the camera
  // fixed, as `starcal attitude` does: at the noise with the models applied, far above without.
  const GroundSeries night = MakeGroundSeries(23, 100, amplitude_px, sigma_px);
  CalibrationFrame corrected = night.frames[2];
  ApplyGroundModels(read, &corrected);
  const CalibrationResult with = pipeline::SolveAttitudesWithFixedCamera({corrected}, cal.camera);
  const CalibrationResult without = pipeline::SolveAttitudesWithFixedCamera({night.frames[2]}, cal.camera);
  const double pitch = s.truth.sensor.pixel_pitch_um;
  const double with_px = with.fit.residual_rms_um / pitch, without_px = without.fit.residual_rms_um / pitch;
  std::printf("new frame, camera fixed: residual RMS %.4f px with the ground models, %.4f px without (noise %.3f)\n",
              with_px, without_px, sigma_px);
  EXPECT_LT(with_px, 1.25 * sigma_px);
  EXPECT_GT(without_px, 2.0 * with_px);
  // Attitudes are those of the calibration's gauge (its principal point and tilt trade against
  // a rotation G of the camera: cam_from_icrs = G * true); the new frame must share that G.
  auto gauge_rotation = [](const Eigen::Quaterniond& estimated, const Eigen::Quaterniond& truth) {
    return estimated * truth.inverse();
  };
  const Eigen::Quaterniond g_calibration = gauge_rotation(cal.frames[2].cam_from_icrs, s.true_attitudes[2]);
  const Eigen::Quaterniond g_with = gauge_rotation(with.frames[0].cam_from_icrs, night.true_attitudes[2]);
  const Eigen::Quaterniond g_without = gauge_rotation(without.frames[0].cam_from_icrs, night.true_attitudes[2]);
  const double with_arcsec = g_with.angularDistance(g_calibration) * kRadToArcsec;
  const double without_arcsec = g_without.angularDistance(g_calibration) * kRadToArcsec;
  std::printf("attitude against the calibration's gauge: %.3f\" with, %.3f\" without (1 px = %.1f\")\n",
              with_arcsec, without_arcsec, pitch * 1e-3 / 35.3 * kRadToArcsec);
  // Within 4 sigma of the two attitudes' predicted errors (roll dominates: ~1.4" each).
  const double sigma_arcsec = std::hypot(with.frames[0].attitude_sigma_rad.norm(),
                                         cal.frames[2].attitude_sigma_rad.norm()) * kRadToArcsec;
  EXPECT_LT(with_arcsec, 4.0 * sigma_arcsec) << "sigma " << sigma_arcsec;
  EXPECT_GT(without_arcsec, 10.0 * with_arcsec);
}

TEST(GroundModels, MalformedBlocksAreOneLineErrorsNamingTheKey) {
  auto error_of = [](const std::string& text) {
    try {
      GroundModelsFromJson(nlohmann::json::parse(text), "cal.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"refraction": {"zenith_ra_deg": 10, "zenith_dec_deg": 95, "a_arcsec": 50}})")
                .find("refraction.zenith_dec_deg"), std::string::npos);
  EXPECT_NE(error_of(R"({"refraction": {"zenith_ra_deg": 10, "zenith_dec_deg": 45}})").find("refraction.a_arcsec' is missing"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"pixel_phase": {"x_sin_px": "0.1", "y_sin_px": []}})").find("pixel_phase.x_sin_px"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"pixel_phase": {"x_sin_px": [1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17], "y_sin_px": []}})")
                .find("more than 16"), std::string::npos);
  EXPECT_NE(error_of(R"([1, 2])").find("cal.json"), std::string::npos);
}

TEST(PixelPhase, MeasuredPxInvertsTheCorrection) {
  PixelPhaseCorrection p;
  p.estimated = true;
  p.x_sin_px = {0.07, -0.01};
  p.y_sin_px = {0.03};
  for (double x : {0.0, 10.25, 511.49, 511.51, 1023.0})
    for (double y : {-0.4, 3.7, 767.5}) {
      const Eigen::Vector2d truth(x, y);
      const Eigen::Vector2d measured = p.MeasuredPx(truth);
      EXPECT_LT((p.CorrectPx(measured) - truth).norm(), 1e-11) << x << " " << y;
    }
  EXPECT_EQ(PixelPhaseCorrection().MeasuredPx({1.3, 2.2}), Eigen::Vector2d(1.3, 2.2));
}

TEST(RefractionEstimate, OptionsAreChecked) {
  JointOptions o = Options(true);
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.refraction.zenith_start_icrs = Eigen::Vector3d(0, 0, 2);
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("unit vector"), std::string::npos);
  o = Options(false, 1);
  o.distortion_degree = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("pixel-phase"), std::string::npos);
  o = Options(false);
  o.sigma_floor_px = -0.1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("sigma floor"), std::string::npos);
  // No stars: the search finds nothing (CalibrateJoint then throws SolveError, not a wrong zenith).
  EXPECT_FALSE(SearchZenith({}, Eigen::VectorXd(), Eigen::MatrixXd(), 0.1, 1000).found);
}

TEST(RefractionEstimate, SpaceFramesGiveNoZenithAboveEveryStar) {
  // Stars all around the sky (a space series): no zenith has every star above 5 deg elevation.
  std::vector<ZenithSearchStar> stars;
  for (int i = 0; i < 6; ++i) {
    ZenithSearchStar st;
    st.direction_icrs = (i % 2 ? -1.0 : 1.0) * Eigen::Vector3d::Unit(i / 2);
    st.cam_from_icrs = Eigen::Quaterniond::FromTwoVectors(st.direction_icrs, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    st.focal_length_mm = 35.0;
    st.sigma_mm = 1e-3;
    stars.push_back(st);
  }
  const ZenithSearchResult r = SearchZenith(stars, Eigen::VectorXd::Ones(12), Eigen::MatrixXd(), 5.0 * kDegToRad, 2000);
  EXPECT_FALSE(r.found);
}

}  // namespace
}  // namespace starcal::calibrate
