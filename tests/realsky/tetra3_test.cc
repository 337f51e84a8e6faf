// The 8 real tetra3 frames end to end: detection, blind identification, joint calibration with
// cubic distortion, and leave-one-frame-out cross-validation. Skipped without the shared data.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <set>

#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/model_selection.h"
#include "starcal/camera/mapping_error.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/holdout.h"
#include "starcal/image/image_io.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/pipeline/run.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {
namespace {

const std::string kFrameDir = std::string(STARCAL_SHARED_DIR) + "/data/real/tetra3";
const char* kPointings[8] = {"Alt40_Azi-135", "Alt40_Azi-45", "Alt40_Azi135", "Alt40_Azi45",
                             "Alt60_Azi-135", "Alt60_Azi-45", "Alt60_Azi135", "Alt60_Azi45"};

// The manifest scripts/real_tetra3_manifest.py writes (time from the file names, as UTC; no site).
series::Manifest Tetra3Manifest(const std::string& folder, const std::string& extension) {
  nlohmann::json j = {
      {"camera", {{"width_px", 1024}, {"height_px", 768}, {"pixel_pitch_um", 6.9}, {"focal_length_mm", 35.0},
                  {"parity", "normal"}}},
      {"catalog", {{"max_magnitude", 9.0}}}};
  for (const char* p : kPointings)
    j["frames"].push_back({{"id", p},
                           {"series", "tetra3"},
                           {"time_utc", "2019-07-29T20:47:26Z"},
                           {"image", folder + "/2019-07-29T204726_" + p + "_Try1" + extension}});
  return series::ParseManifest(j.dump(), "tetra3 test manifest", folder);
}

struct RealRun {
  std::vector<calibrate::FrameReport> reports;
  std::vector<calibrate::CalibrationFrame> frames;
  calibrate::CalibrationResult full;
  HoldoutSummary holdout;
};

// ground_models: the options for ground frames without a site (docs/validation.md): refraction
// estimated (shared zenith + A), the centroids' pixel-phase bias (1 harmonic), 0.05 px sigma floor.
RealRun RunEndToEnd(const series::Manifest& m, bool ground_models = false) {
  RealRun r;
  const catalog::Catalog cat = catalog::Catalog::Load(CatalogOptionsFor(m));
  IdentifyOptions io;
  io.num_threads = 2;
  r.reports = IdentifyFrames(m, cat, io);
  std::vector<int> frame_of_report;
  r.frames = CalibrationFrames(r.reports, &frame_of_report);
  const camera::SensorGeometry sensor{1024, 768, 6.9};
  const Calibrator calibrator = [&](const std::vector<calibrate::CalibrationFrame>& fr) {
    calibrate::JointOptions o;
    o.distortion_degree = 3;
    o.num_threads = 2;
    if (ground_models) {
      o.refraction.estimate = true;
      o.pixel_phase_harmonics = 1;
      o.sigma_floor_px = 0.05;
    }
    return calibrate::CalibrateJoint(fr, sensor, 35.0, o);
  };
  if (r.frames.size() < 3) return r;
  r.full = calibrator(r.frames);
  r.holdout = RunHoldout(r.frames, calibrator);
  return r;
}

TEST(Tetra3RealFrames, AllIdentifiedAndFocalLengthStableAcrossFolds) {
  if (!std::filesystem::exists(kFrameDir + "/2019-07-29T204726_Alt40_Azi45_Try1.tiff"))
    GTEST_SKIP() << "shared tetra3 frames not found in " << kFrameDir;
  const auto t0 = std::chrono::steady_clock::now();
  const RealRun r = RunEndToEnd(Tetra3Manifest(kFrameDir, ".tiff"));
  for (const auto& rep : r.reports) EXPECT_EQ(rep.status, calibrate::FrameStatus::kOk) << rep.frame_id << ": " << rep.reason;
  ASSERT_EQ(r.frames.size(), 8u);
  for (const auto& f : r.full.frames) EXPECT_TRUE(f.used) << f.reason;
  const double pitch_mm = 6.9e-3;
  // The lens is a 35 mm: the calibrated f lies within 2% of it (the label, independent truth).
  EXPECT_NEAR(r.full.camera.focal_length_mm, 35.0, 0.7);
  ASSERT_EQ(r.holdout.folds_ok, 8);
  std::printf("full fit: f = %.4f mm, x0 = %.2f, y0 = %.2f px, RMS %.4f px; hold-out: RMS %.4f px, "
              "f spread %.3f px, x0 spread %.3f px, y0 spread %.3f px (%.1f s)\n",
              r.full.camera.focal_length_mm, r.full.camera.principal_point_px().x(),
              r.full.camera.principal_point_px().y(), r.full.fit.residual_rms_um * 1e-3 / pitch_mm,
              r.holdout.heldout_rms_px, r.holdout.f_spread_px, r.holdout.x0_spread_px, r.holdout.y0_spread_px,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  for (const auto& f : r.holdout.folds) {
    std::printf("  fold %d %-14s f %.4f mm x0 %.2f y0 %.2f held-out %.4f px (%d stars, %d rejected)\n", f.fold,
                f.frame_id.c_str(), f.f_mm, f.x0_px, f.y0_px, f.heldout_rms_px, f.stars, f.stars_rejected);
    EXPECT_GE(f.stars, 15) << f.frame_id;
    // Each fold's f agrees with the all-frames fit to within half a pixel.
    EXPECT_NEAR(f.f_mm / pitch_mm, r.full.camera.focal_length_mm / pitch_mm, 0.5) << f.frame_id;
  }
  EXPECT_LT(r.holdout.f_spread_px, 0.5);
  // Held-out residuals: sub-pixel, and not better than the training fit can explain.
  EXPECT_LT(r.holdout.heldout_rms_px, 0.25);
  EXPECT_GT(r.holdout.heldout_rms_px, 0.5 * r.full.fit.residual_rms_um * 1e-3 / pitch_mm);
}

TEST(Tetra3RealFrames, GroundModelsRecoverTheFileNamePointingsAndCutHeldOutResiduals) {
  if (!std::filesystem::exists(kFrameDir + "/2019-07-29T204726_Alt40_Azi45_Try1.tiff"))
    GTEST_SKIP() << "shared tetra3 frames not found in " << kFrameDir;
  const series::Manifest m = Tetra3Manifest(kFrameDir, ".tiff");
  const RealRun plain = RunEndToEnd(m);
  const RealRun ground = RunEndToEnd(m, true);
  ASSERT_EQ(ground.holdout.folds_ok, 8);
  ASSERT_TRUE(ground.full.refraction.estimated);
  const calibrate::RefractionEstimate& refr = ground.full.refraction;
  std::printf("ground models: A = %.1f +- %.1f\", zenith RA %.2f Dec %.2f deg (+- %.2f); pixel phase x %.4f +- %.4f, "
              "y %.4f +- %.4f px; held-out %.4f px (plain %.4f), f spread %.3f px\n",
              refr.a_rad * kRadToArcsec, refr.sigma_a_rad * kRadToArcsec, refr.ZenithRaDeg(), refr.ZenithDecDeg(),
              refr.sigma_zenith_rad * kRadToDeg, ground.full.pixel_phase.x_sin_px.at(0),
              ground.full.pixel_phase.x_sigma_px.at(0), ground.full.pixel_phase.y_sin_px.at(0),
              ground.full.pixel_phase.y_sigma_px.at(0), ground.holdout.heldout_rms_px, plain.holdout.heldout_rms_px,
              ground.holdout.f_spread_px);
  // Independent truth: the file names give each frame's elevation and azimuth. The zenith was
  // searched blind, yet every boresight's elevation and azimuth (from north, towards east) match.
  const Eigen::Vector3d z = refr.zenith_icrs;
  const Eigen::Vector3d north = (Eigen::Vector3d::UnitZ() - z.z() * z).normalized(), east = north.cross(z);
  for (size_t i = 0; i < ground.frames.size(); ++i) {
    const std::string id = ground.frames[i].frame_id;  // e.g. Alt40_Azi-135
    const double alt_deg = std::stod(id.substr(3, 2));
    const double az_deg = std::stod(id.substr(id.find("Azi") + 3));
    const Eigen::Vector3d b = ground.full.frames[i].cam_from_icrs.inverse() * Eigen::Vector3d::UnitZ();
    const double el = std::asin(b.dot(z)) * kRadToDeg;
    const double az = std::atan2(b.dot(east), b.dot(north)) * kRadToDeg;
    std::printf("  %-14s elevation %.2f deg, azimuth %.1f deg\n", id.c_str(), el, az);
    EXPECT_NEAR(el, alt_deg, 4.0) << id;
    EXPECT_NEAR(std::remainder(az - az_deg, 360.0), 0.0, 6.0) << id;
  }
  // A physical refraction constant (58" at sea level and 15 C; 40-60" from 0 to 3 km).
  EXPECT_GT(refr.a_rad * kRadToArcsec, 35.0);
  EXPECT_LT(refr.a_rad * kRadToArcsec, 70.0);
  // The pixel-phase bias is measured, not noise.
  EXPECT_GT(ground.full.pixel_phase.x_sin_px[0], 5.0 * ground.full.pixel_phase.x_sigma_px[0]);
  // Better on stars the calibration never saw, and f still stable across folds.
  EXPECT_LT(ground.holdout.heldout_rms_px, 0.9 * plain.holdout.heldout_rms_px);
  EXPECT_LT(ground.holdout.f_spread_px, 0.5);
}

// Issue 15: the default degree-5 fit of every 7-frame fold reaches the 8-frame basin (the
// continuation in degree, each degree's first rejection decided at the converged degree below;
// before, 5 of the 8 folds ended near (510, 418) px instead of (520, 389) px), and the model
// chosen by the data holds out better than 0.09 px per axis.
TEST(Tetra3RealFrames, ChosenModelHoldsOutAndItsFoldsReachTheEightFrameBasin) {
  if (!std::filesystem::exists(kFrameDir + "/2019-07-29T204726_Alt40_Azi45_Try1.tiff"))
    GTEST_SKIP() << "shared tetra3 frames not found in " << kFrameDir;
  const series::Manifest m = Tetra3Manifest(kFrameDir, ".tiff");
  const catalog::Catalog cat = catalog::Catalog::Load(CatalogOptionsFor(m));
  IdentifyOptions io;
  io.num_threads = 2;
  std::vector<int> frame_of_report;
  const auto frames = CalibrationFrames(IdentifyFrames(m, cat, io), &frame_of_report);
  ASSERT_EQ(frames.size(), 8u);
  const camera::SensorGeometry sensor{1024, 768, 6.9};
  calibrate::JointOptions o;  // the joint fit's defaults: degree 5, continuation in degree
  const calibrate::CalibrationResult full = calibrate::CalibrateJoint(frames, sensor, 35.0, o);
  const Eigen::Vector2d pp8 = full.camera.principal_point_px();
  std::printf("8 frames, degree 5: x0 %.2f y0 %.2f px, f %.4f mm\n", pp8.x(), pp8.y(), full.camera.focal_length_mm);
  for (size_t k = 0; k < frames.size(); ++k) {
    std::vector<calibrate::CalibrationFrame> training = frames;
    training.erase(training.begin() + k);
    const calibrate::CalibrationResult fold = calibrate::CalibrateJoint(training, sensor, 35.0, o);
    const Eigen::Vector2d pp = fold.camera.principal_point_px();
    std::printf("  without %-14s x0 %.2f y0 %.2f px, f %.4f mm, RMS %.4f px\n", frames[k].frame_id.c_str(), pp.x(),
                pp.y(), fold.camera.focal_length_mm, fold.fit.residual_rms_um / 6.9);
    // Before the continuation decided each degree's first rejection at the converged degree
    // below, 5 of the 8 folds ended in a worse basin (principal point near (510, 418) px, fit RMS
    // 0.115 px instead of 0.100 px): the degree-5 Huber fit with every star pulled there and the
    // rejection decided from it locked that inlier set in.
    EXPECT_LT((pp - pp8).norm(), 3.0) << frames[k].frame_id;
    EXPECT_LT(fold.fit.residual_rms_um / 6.9, 0.105) << frames[k].frame_id;
  }
  // One frame alone: the principal point held, the degree capped; the mapping over the whole
  // sensor within 1 px of the 8-frame calibration after the best rotation.
  for (const auto& frame : frames) {
    calibrate::ModelSelectionOptions one_options;  // K_f of the frame's stars on 20 x 20 cells, as the CLI gives it
    std::set<int> cells;
    for (const auto& st : frame.stars)
      cells.insert(static_cast<int>(st.measured_px.y() / 768 * 20) * 20 + static_cast<int>(st.measured_px.x() / 1024 * 20));
    one_options.field_fill = cells.size() / 400.0;
    const calibrate::ModelSelection one = calibrate::SelectJointModel({frame}, sensor, 35.0, o, one_options);
    const calibrate::CalibrationResult r = calibrate::CalibrateJoint({frame}, sensor, 35.0, one.chosen);
    const camera::MappingErrorResult me = camera::MappingError(full.camera, r.camera);
    std::printf("  %-14s alone: degree %d, %d stars, mapping vs 8 frames RMS %.3f px, max %.3f px\n",
                frame.frame_id.c_str(), one.chosen.distortion_degree, r.fit.observations, me.rms_um / 6.9,
                me.max_um / 6.9);
    EXPECT_TRUE(one.chosen.hold_principal_point);
    EXPECT_LT(me.max_um / 6.9, 1.0) << frame.frame_id;
  }
  calibrate::ModelSelectionOptions so;
  so.refraction_allowed = true;  // no site
  const calibrate::ModelSelection sel = calibrate::SelectJointModel(frames, sensor, 35.0, o, so);
  for (const auto& line : calibrate::ModelSelectionLines(sel)) std::printf("%s\n", line.c_str());
  ASSERT_GE(sel.chosen_candidate, 0);
  EXPECT_EQ(sel.folds, 8);
  EXPECT_LE(sel.candidates[sel.chosen_candidate].score, 0.090);
  // The chosen model's seven-frame folds all reach the basin of its eight-frame solution.
  const calibrate::CalibrationResult chosen8 = calibrate::CalibrateJoint(frames, sensor, 35.0, sel.chosen);
  const Eigen::Vector2d pp_chosen = chosen8.camera.principal_point_px();
  for (size_t k = 0; k < frames.size(); ++k) {
    std::vector<calibrate::CalibrationFrame> training = frames;
    training.erase(training.begin() + k);
    const Eigen::Vector2d pp = calibrate::CalibrateJoint(training, sensor, 35.0, sel.chosen).camera.principal_point_px();
    std::printf("  chosen model without %-14s x0 %.2f y0 %.2f px\n", frames[k].frame_id.c_str(), pp.x(), pp.y());
    EXPECT_LT((pp - pp_chosen).norm(), 4.0) << frames[k].frame_id;
  }
}

TEST(Tetra3RealFrames, JpegCopiesRunEndToEnd) {
  const std::string jpeg = kFrameDir + "/jpeg";
  if (!std::filesystem::exists(jpeg + "/2019-07-29T204726_Alt40_Azi45_Try1.jpg"))
    GTEST_SKIP() << "shared tetra3 JPEG frames not found in " << jpeg;
  const RealRun r = RunEndToEnd(Tetra3Manifest(jpeg, ".jpg"));
  int ok = 0;
  for (const auto& rep : r.reports) ok += rep.status == calibrate::FrameStatus::kOk;
  std::printf("JPEG: %d/8 identified", ok);
  ASSERT_GE(r.frames.size(), 3u);
  std::printf("; f = %.4f mm, RMS %.4f px; hold-out RMS %.4f px over %d folds, f spread %.3f px\n",
              r.full.camera.focal_length_mm, r.full.fit.residual_rms_um / 6.9, r.holdout.heldout_rms_px,
              r.holdout.folds_ok, r.holdout.f_spread_px);
  EXPECT_EQ(ok, 8);
  EXPECT_NEAR(r.full.camera.focal_length_mm, 35.0, 0.7);
  EXPECT_LT(r.holdout.heldout_rms_px, 0.6);
}

// Issue 16, mirrored optics: the 8 frames mirrored in memory (x' = W-1-x), run with parity
// auto, are identified 8/8 with parity flipped and calibrate to the same camera mirrored:
// x0' = W-1-x0, y0 and f equal, the distortion field and the attitudes the same (flipped
// parity reverses the sensor x axis before the model, camera/sensor_geometry.h).
image::Image Mirrored(const image::Image& in) {
  image::Image out(in.width_px(), in.height_px(), in.format());
  for (int y = 0; y < in.height_px(); ++y)
    for (int x = 0; x < in.width_px(); ++x) out.set(in.width_px() - 1 - x, y, in.at(x, y));
  return out;
}

TEST(Tetra3RealFrames, MirroredCopiesIdentifyFlippedAndCalibrateToTheSameCameraMirrored) {
  if (!std::filesystem::exists(kFrameDir + "/2019-07-29T204726_Alt40_Azi45_Try1.tiff"))
    GTEST_SKIP() << "shared tetra3 frames not found in " << kFrameDir;
  const auto t0 = std::chrono::steady_clock::now();
  const series::Manifest normal = Tetra3Manifest(kFrameDir, ".tiff");
  series::Manifest mirrored = normal;
  mirrored.camera.parity = Parity::kAuto;
  for (auto& f : mirrored.frames) {
    f.image = std::make_shared<const image::Image>(Mirrored(image::ReadImage(f.image_path)));
    f.image_path.clear();
  }
  const catalog::Catalog cat = catalog::Catalog::Load(CatalogOptionsFor(normal));
  RunOptions options;
  options.identify.num_threads = 2;
  options.calibration.distortion_degree = 3;
  const RunResult a = pipeline::Run(options, normal, cat);
  const RunResult b = pipeline::Run(options, mirrored, cat);
  for (const auto& r : b.reports) {
    EXPECT_EQ(r.status, calibrate::FrameStatus::kOk) << r.frame_id << ": " << r.reason;
    EXPECT_EQ(r.parity, Parity::kFlipped) << r.frame_id;
  }
  ASSERT_EQ(a.frames.size(), 8u);
  ASSERT_EQ(b.frames.size(), 8u);
  EXPECT_EQ(b.parity.parity, Parity::kFlipped);
  EXPECT_EQ(b.parity.frames_flipped, 8);
  const camera::CameraModel& ca = a.calibration.camera;
  const camera::CameraModel& cb = b.calibration.camera;
  EXPECT_EQ(cb.sensor.parity, Parity::kFlipped);
  const double pitch_mm = 6.9e-3;
  // 1-sigma of x0, y0 (px) and f (um) of each, and their combination.
  auto sigma = [](const calibrate::CalibrationResult& r, int k) { return std::sqrt(r.covariance(k, k)); };
  auto both = [&](int k) { return std::hypot(sigma(a.calibration, k), sigma(b.calibration, k)); };
  const Eigen::Vector2d pa = ca.principal_point_px(), pb = cb.principal_point_px();
  const double dx0_px = pb.x() - (1023.0 - pa.x()), dy0_px = pb.y() - pa.y();
  const double df_um = (cb.focal_length_mm - ca.focal_length_mm) * 1e3;
  // The distortion field: the mirrored camera read as a normal one must be the original camera.
  camera::CameraModel unmirrored = cb;
  unmirrored.sensor.parity = Parity::kNormal;
  const camera::MappingErrorResult me = camera::MappingError(ca, unmirrored);
  double worst_coefficient_sigmas = 0.0;
  const Eigen::VectorXd dc = cb.FullPolynomialCoeffsUm() - ca.FullPolynomialCoeffsUm();
  for (int k = 0; k < dc.size(); ++k) {
    const double s = std::hypot(a.calibration.distortion_sigma_um[k], b.calibration.distortion_sigma_um[k]);
    if (s > 0) worst_coefficient_sigmas = std::max(worst_coefficient_sigmas, std::abs(dc[k]) / s);
  }
  // Attitude and principal point trade against each other; what is observable is the sky seen by
  // each physical pixel: pixel p of a frame and pixel (W-1-x, y) of its mirror copy.
  double worst_sky_px = 0.0;
  for (size_t i = 0; i < 8; ++i)
    for (const Eigen::Vector2d& p : camera::PixelGridPx(ca.sensor, 9, 7)) {
      const Eigen::Vector3d sa = a.calibration.frames[i].cam_from_icrs.conjugate() * ca.DirectionFromPixel(p);
      const Eigen::Vector3d sb = b.calibration.frames[i].cam_from_icrs.conjugate() *
                                 cb.DirectionFromPixel(Eigen::Vector2d(1023.0 - p.x(), p.y()));
      worst_sky_px = std::max(worst_sky_px, std::atan2(sa.cross(sb).norm(), sa.dot(sb)) * ca.focal_length_mm / pitch_mm);
    }
  std::printf("mirrored: %s; x0' = %.3f px (W-1-x0 = %.3f, diff %+.4f px, sigma %.3f), y0' = %.3f px (diff %+.4f, "
              "sigma %.3f), f' = %.5f mm (diff %+.4f um, sigma %.3f um); distortion field vs original mirrored RMS "
              "%.4f px, max %.4f px; worst coefficient difference %.3f sigma; sky of each pixel within %.4f px; RMS %.4f "
              "vs %.4f px, %d vs %d stars (%.1f s)\n",
              b.parity.Describe().c_str(), pb.x(), 1023.0 - pa.x(), dx0_px, both(0) * 1e3 / 6.9, pb.y(), dy0_px,
              both(1) * 1e3 / 6.9, cb.focal_length_mm, df_um, both(2) * 1e3, me.rms_um * 1e-3 / pitch_mm,
              me.max_um * 1e-3 / pitch_mm, worst_coefficient_sigmas, worst_sky_px,
              b.calibration.fit.residual_rms_um * 1e-3 / pitch_mm, a.calibration.fit.residual_rms_um * 1e-3 / pitch_mm,
              b.calibration.fit.observations, a.calibration.fit.observations,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  // The detections of a mirrored image are not bit-mirrored (measured: the fits differ by up to
  // 1.5 sigma), so the bounds are 2 combined sigmas, and a tenth of the 0.1 px fit RMS for the map.
  EXPECT_LT(std::abs(dx0_px), 2.0 * both(0) * 1e3 / 6.9);
  EXPECT_LT(std::abs(dy0_px), 2.0 * both(1) * 1e3 / 6.9);
  EXPECT_LT(std::abs(df_um), 2.0 * both(2) * 1e3);
  EXPECT_LT(worst_coefficient_sigmas, 2.0);
  EXPECT_LT(me.rms_um * 1e-3 / pitch_mm, 0.03);
  EXPECT_LT(me.max_um * 1e-3 / pitch_mm, 0.15);
  // Measured 0.155 px at the corners (663 vs 656 stars: the two star sets differ by ~1%).
  EXPECT_LT(worst_sky_px, 0.25);  // the same proper rotations up to the principal-point trade
}

}  // namespace
}  // namespace starcal::pipeline
