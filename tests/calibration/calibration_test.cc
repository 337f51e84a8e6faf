// starcal::Calibration against its parts evaluated directly (camera model, analytic temperature
// law, colour-term coefficients added by hand, pixel-phase series) and its domain.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "starcal/calibration/calibration.h"
#include "starcal/camera/camera_json.h"
#include "starcal/camera/polynomial_distortion.h"

namespace starcal {
namespace {

using camera::CameraModel;
using camera::PolynomialDistortion;
using nlohmann::json;

constexpr int kDegree = 3;

CameraModel DistortedCamera() {
  const camera::SensorGeometry sensor{1024, 768, 5.5};
  const int n = PolynomialDistortion::NumTerms(kDegree);
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * n);
  // A few um of distortion in the gauge-free terms (squares and cubes).
  for (int k = 3; k < n; ++k) {
    c[k] = 1.5 * std::sin(1.0 + k);
    c[n + k] = -1.1 * std::cos(0.5 + k);
  }
  return CameraModel::Polynomial(sensor, 35.0, {0.012, -0.020}, kDegree, c);
}

// A full calibration.json: the camera, a temperature law, a colour term of class M and a
// pixel-phase block.
json FullCalibrationJson(const CameraModel& cam) {
  json j = camera::ToJson(cam);
  j["uncertainty"] = {{"principal_point_x_px", 0.25}, {"principal_point_y_px", 0.3}, {"focal_length_um", 0.8}};
  j["temperature_model"] = {
      {"type", "polynomial"},
      {"sensor", "T4"},
      {"reference_temperature_c", 20.0},
      {"valid_range_c", {10.0, 30.0}},
      {"focal_length_mm", {{"coefficients", {35.001, 1.2e-3, 2e-6}}}},
      {"principal_point_u_mm", {{"coefficients", {0.013, -1e-5}}}},
      {"principal_point_v_mm", {{"coefficients", {-0.021}}}}};
  const int n1 = PolynomialDistortion::NumTerms(1);
  json du = json::array(), dv = json::array();
  for (int k = 0; k < n1; ++k) {
    du.push_back(0.1 * (k + 1));
    dv.push_back(-0.05 * (k + 1));
  }
  j["colour_model"] = {{"type", "per_class_polynomial"},
                       {"degree", 1},
                       {"normalisation_radius_mm", cam.sensor.NormalisationRadiusMm()},
                       {"classes", {{"M", {{"du_um", du}, {"dv_um", dv}}}}}};
  j["pixel_phase"] = {{"x_sin_px", {0.02, -0.004}}, {"y_sin_px", {0.015}}};
  return j;
}

TEST(Calibration, NoConditionsIsTheCameraModel) {
  const CameraModel cam = DistortedCamera();
  const Calibration cal = Calibration::FromJson(FullCalibrationJson(cam), "cal.json");
  EXPECT_EQ(cal.focal_length_mm(), cam.focal_length_mm);
  EXPECT_TRUE(cal.uncertainty().known);
  EXPECT_EQ(cal.uncertainty().focal_length_um, 0.8);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(511.5, 383.5), Eigen::Vector2d(1023, 767),
                                  Eigen::Vector2d(-50, 800)}) {
    const Eigen::Vector3d d = cal.DirectionFromPixel(p);
    EXPECT_EQ(d, cam.DirectionFromPixel(p));  // the same arithmetic: bit-identical
    EXPECT_NEAR(d.norm(), 1.0, 1e-15);
    EXPECT_LT((cal.PixelFromDirection(d) - p).norm(), 1e-9);
  }
}

TEST(Calibration, TemperatureLawAnalyticAndClamped) {
  const CameraModel cam = DistortedCamera();
  const Calibration cal = Calibration::FromJson(FullCalibrationJson(cam), "cal.json");
  Conditions at25;
  at25.temperature_c = 25.0;
  const CameraModel c25 = cal.CameraFor(at25);
  EXPECT_NEAR(c25.focal_length_mm, 35.001 + 1.2e-3 * 5 + 2e-6 * 25, 1e-14);
  EXPECT_NEAR(c25.principal_point_mm.x(), 0.013 - 5e-5, 1e-15);
  EXPECT_NEAR(c25.principal_point_mm.y(), -0.021, 1e-15);
  EXPECT_EQ(c25.du_coeffs_um, cam.du_coeffs_um);  // distortion held
  EXPECT_FALSE(cal.TemperatureClamped(at25));
  // By sensor name: the law's sensor is used.
  Conditions by_sensor;
  by_sensor.temperatures_c = {{"T2", -100.0}, {"T4", 25.0}};
  EXPECT_EQ(cal.CameraFor(by_sensor).focal_length_mm, c25.focal_length_mm);
  // Outside [10, 30] C: evaluated at the nearest end, and said so.
  Conditions at40;
  at40.temperature_c = 40.0;
  Conditions at30;
  at30.temperature_c = 30.0;
  EXPECT_TRUE(cal.TemperatureClamped(at40));
  EXPECT_EQ(cal.CameraFor(at40).focal_length_mm, cal.CameraFor(at30).focal_length_mm);
  const Eigen::Vector2d p(900, 100);
  EXPECT_NE(cal.DirectionFromPixel(p, at25), cal.DirectionFromPixel(p));
  EXPECT_LT((cal.PixelFromDirection(cal.DirectionFromPixel(p, at25), at25) - p).norm(), 1e-9);
  // Refusals: NaN, the sensor missing, both forms, no law at all.
  Conditions nan_t;
  nan_t.temperature_c = std::nan("");
  EXPECT_THROW(cal.DirectionFromPixel(p, nan_t), OptionsError);
  Conditions other_sensor;
  other_sensor.temperatures_c = {{"T2", 20.0}};
  EXPECT_THROW(cal.CameraFor(other_sensor), OptionsError);
  Conditions both = at25;
  both.temperatures_c = {{"T4", 25.0}};
  EXPECT_THROW(cal.CameraFor(both), OptionsError);
  const Calibration plain(cam, "plain.json");
  try {
    plain.DirectionFromPixel(p, at25);
    ADD_FAILURE() << "a temperature without a temperature model was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("plain.json: has no temperature model"), std::string::npos) << e.what();
  }
}

TEST(Calibration, ColourTermAddsTheClassField) {
  const CameraModel cam = DistortedCamera();
  const Calibration cal = Calibration::FromJson(FullCalibrationJson(cam), "cal.json");
  Conditions m;
  m.spectral_class = 'M';
  const CameraModel cm = cal.CameraFor(m);
  const int n1 = PolynomialDistortion::NumTerms(1);
  for (int k = 0; k < cm.du_coeffs_um.size(); ++k) {
    EXPECT_NEAR(cm.du_coeffs_um[k], cam.du_coeffs_um[k] + (k < n1 ? 0.1 * (k + 1) : 0.0), 1e-15);
    EXPECT_NEAR(cm.dv_coeffs_um[k], cam.dv_coeffs_um[k] + (k < n1 ? -0.05 * (k + 1) : 0.0), 1e-15);
  }
  Conditions k;
  k.spectral_class = 'K';
  EXPECT_THROW(cal.CameraFor(k), InputError);
  EXPECT_THROW(Calibration(cam).CameraFor(m), InputError);
}

TEST(Calibration, PixelPhaseCorrectsCentroidsAndInvertsExactly) {
  const CameraModel cam = DistortedCamera();
  const Calibration cal = Calibration::FromJson(FullCalibrationJson(cam), "cal.json");
  Conditions phase;
  phase.pixel_phase = true;
  const Eigen::Vector2d measured(300.2, 200.4);
  const double kTwoPi = 2 * M_PI;
  const Eigen::Vector2d corrected(300.2 + 0.02 * std::sin(kTwoPi * 0.2) - 0.004 * std::sin(2 * kTwoPi * 0.2),
                                  200.4 + 0.015 * std::sin(kTwoPi * 0.4));
  EXPECT_LT((cal.DirectionFromPixel(measured, phase) - cam.DirectionFromPixel(corrected)).norm(), 1e-15);
  EXPECT_LT((cal.PixelFromDirection(cal.DirectionFromPixel(measured, phase), phase) - measured).norm(), 1e-9);
  EXPECT_THROW(Calibration(cam).DirectionFromPixel(measured, phase), InputError);
}

TEST(Calibration, OutsideTheDomainIsRefused) {
  const CameraModel cam = DistortedCamera();
  const Calibration cal(cam, "cal.json");
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(1e308, 0), Eigen::Vector2d(NAN, 3), Eigen::Vector2d(-200, 10),
                                  Eigen::Vector2d(10, 1e6)})
    EXPECT_THROW(cal.DirectionFromPixel(p), DomainError) << p.transpose();
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 1e-9),
                                  Eigen::Vector3d(NAN, 0, 1), Eigen::Vector3d(1, 0, 0)})
    EXPECT_THROW(cal.PixelFromDirection(d), DomainError) << d.transpose();
  // A coefficient of 1e308 maps nothing to a finite direction: refused, not 0,0,0 or nan.
  json j = camera::ToJson(cam);
  j["distortion"]["terms"][5]["coefficient_um"] = 1e308;
  const Calibration wild = Calibration::FromJson(j, "wild.json");
  EXPECT_THROW(wild.DirectionFromPixel(Eigen::Vector2d(1000, 700)), DomainError);
}

TEST(Calibration, MalformedBlocksNameTheFileAndKey) {
  const CameraModel cam = DistortedCamera();
  auto message = [](const json& j) -> std::string {
    try {
      Calibration::FromJson(j, "bad.json");
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  json j = FullCalibrationJson(cam);
  j["temperature_model"].erase("valid_range_c");
  EXPECT_NE(message(j).find("bad.json: 'temperature_model.valid_range_c' is missing"), std::string::npos) << message(j);
  j = FullCalibrationJson(cam);
  j["temperature_model"]["focal_length_mm"]["coefficients"] = json::array();
  EXPECT_NE(message(j).find("temperature_model.focal_length_mm.coefficients' is empty"), std::string::npos) << message(j);
  j = FullCalibrationJson(cam);
  j["colour_model"]["classes"]["M"]["du_um"] = {1.0};
  EXPECT_NE(message(j).find("'colour_model.classes.M.du_um' must be an array of 3 numbers"), std::string::npos)
      << message(j);
  j = FullCalibrationJson(cam);
  j["distortion"]["terms"] = json::array();
  EXPECT_NE(message(j).find("bad.json"), std::string::npos) << message(j);
  EXPECT_NE(message(j).find("terms"), std::string::npos) << message(j);
}


// A flipped readout (camera/sensor_geometry.h) through calibration.json: written, loaded from
// the file, and applied with every condition, it maps the mirrored pixel (W-1-x, y) to the
// direction the normal calibration gives pixel (x, y), and back.
TEST(Calibration, FlippedParityRoundTripsThroughTheFileAndMapsMirroredPixels) {
  const CameraModel normal = DistortedCamera();
  CameraModel flipped = normal;
  flipped.sensor.parity = Parity::kFlipped;
  const json j = FullCalibrationJson(flipped);
  ASSERT_EQ(j.at("parity"), "flipped");
  const std::string path = ::testing::TempDir() + "/flipped_calibration.json";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    const std::string text = j.dump(2);
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  }
  const Calibration cal = Calibration::Load(path);
  const Calibration reference = Calibration::FromJson(FullCalibrationJson(normal), "normal.json");
  EXPECT_EQ(cal.sensor().parity, Parity::kFlipped);
  EXPECT_EQ(camera::ToJson(cal.camera()), camera::ToJson(flipped));
  EXPECT_NEAR(cal.principal_point_px().x(), 1023 - reference.principal_point_px().x(), 1e-9);
  Conditions warm;
  warm.temperature_c = 27.0;
  warm.spectral_class = 'M';
  warm.pixel_phase = true;
  for (const Conditions& conditions : {Conditions(), warm}) {
    for (const Eigen::Vector2d p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(300.2, 200.4), Eigen::Vector2d(1023, 767)}) {
      const Eigen::Vector2d mirrored(1023 - p.x(), p.y());
      const Eigen::Vector3d d = reference.DirectionFromPixel(p, conditions);
      EXPECT_LT((cal.DirectionFromPixel(mirrored, conditions) - d).norm(), 1e-13);
      EXPECT_LT((cal.PixelFromDirection(d, conditions) - mirrored).norm(), 1e-8);
    }
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace starcal
