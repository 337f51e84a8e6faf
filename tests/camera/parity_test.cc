// Readout parity (sensor_geometry.h): a flipped sensor reverses the pixel x axis before the
// model, so a mirrored image (x' = W-1-x) of a normal camera is the same camera with flipped
// parity: same (u0, v0), f and distortion, the same directions, and a proper-rotation attitude.
#include <gtest/gtest.h>

#include "starcal/camera/camera_json.h"
#include "starcal/camera/mapping_error.h"
#include "starcal/core/error.h"
#include "test_cameras.h"

namespace starcal::camera {
namespace {

using testing::OgvtSensor;

Eigen::Vector2d Mirrored(const SensorGeometry& s, const Eigen::Vector2d& px) {
  return {s.width_px - 1.0 - px.x(), px.y()};
}

std::vector<CameraModel> NormalCameras() {
  const SensorGeometry s = OgvtSensor();
  const Eigen::Vector2d pp(0.031, -0.017);
  return {CameraModel::Pinhole(s, testing::kOgvtFocalLengthMm, pp),
          CameraModel::Polynomial(s, testing::kOgvtFocalLengthMm, pp, 5, testing::RandomFullCoeffsUm(5, 7, 4.0)),
          CameraModel::BrownConrady(s, testing::kOgvtFocalLengthMm, pp, {-1.1e-3, 2.0e-4, 1e-5, 1.5e-5, -1.0e-5})};
}

CameraModel Flipped(CameraModel model) {
  model.sensor.parity = Parity::kFlipped;
  return model;
}

TEST(Parity, SensorCoordinatesOfAMirroredPixelAreTheNormalOnes) {
  SensorGeometry normal = OgvtSensor(), flipped = OgvtSensor();
  flipped.parity = Parity::kFlipped;
  for (const Eigen::Vector2d px : {Eigen::Vector2d(0, 0), Eigen::Vector2d(123.25, 3000.5), Eigen::Vector2d(5119, 17)}) {
    const Eigen::Vector2d mm = normal.SensorMmFromPixel(px);
    EXPECT_NEAR((flipped.SensorMmFromPixel(Mirrored(normal, px)) - mm).norm(), 0.0, 1e-12);
    EXPECT_NEAR((flipped.PixelFromSensorMm(mm) - Mirrored(normal, px)).norm(), 0.0, 1e-9);
    // u runs along decreasing column, v unchanged.
    EXPECT_DOUBLE_EQ(flipped.SensorMmFromPixel(px).x(), -mm.x());
    EXPECT_DOUBLE_EQ(flipped.SensorMmFromPixel(px).y(), mm.y());
  }
  SensorGeometry automatic = OgvtSensor();
  automatic.parity = Parity::kAuto;
  std::string why;
  EXPECT_FALSE(automatic.IsValid(&why));
  EXPECT_NE(why.find("auto"), std::string::npos) << why;
}

TEST(Parity, EveryModelMapsTheMirroredPixelToTheSameDirection) {
  for (const CameraModel& normal : NormalCameras()) {
    const CameraModel flipped = Flipped(normal);
    SCOPED_TRACE(DistortionKindName(normal.distortion_kind));
    // Principal point mirrored: x0' = W-1-x0, y0' = y0.
    EXPECT_NEAR(flipped.principal_point_px().x(), normal.sensor.width_px - 1 - normal.principal_point_px().x(), 1e-9);
    EXPECT_NEAR(flipped.principal_point_px().y(), normal.principal_point_px().y(), 1e-12);
    for (const Eigen::Vector2d& px : PixelGridPx(normal.sensor, 9, 7)) {
      const Eigen::Vector3d d = normal.DirectionFromPixel(px);
      EXPECT_LT((flipped.DirectionFromPixel(Mirrored(normal.sensor, px)) - d).norm(), 1e-14);
      const auto back = flipped.PixelFromDirection(d);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT((*back - Mirrored(normal.sensor, px)).norm(), 1e-8);
    }
    // The flipped camera's own pixels: +X of the camera frame along decreasing column.
    const Eigen::Vector2d centre = flipped.principal_point_px();
    EXPECT_LT(flipped.DirectionFromPixel(centre + Eigen::Vector2d(100, 0)).x(), 0.0);
    EXPECT_GT(flipped.DirectionFromPixel(centre + Eigen::Vector2d(0, 100)).y(), 0.0);
  }
}

TEST(Parity, MappingErrorRefusesModelsOfDifferentParity) {
  const CameraModel normal = NormalCameras()[1];
  EXPECT_THROW(MappingError(normal, Flipped(normal)), OptionsError);
  EXPECT_NEAR(MappingError(Flipped(normal), Flipped(normal)).max_um, 0.0, 1e-9);
}

TEST(Parity, JsonRoundTripCarriesTheParity) {
  for (const CameraModel& normal : NormalCameras()) {
    const nlohmann::json plain = ToJson(normal);
    EXPECT_FALSE(plain.contains("parity"));  // files of normal cameras unchanged
    EXPECT_EQ(CameraModelFromJson(plain, "normal.json").sensor.parity, Parity::kNormal);
    const nlohmann::json j = ToJson(Flipped(normal));
    ASSERT_TRUE(j.contains("parity"));
    EXPECT_EQ(j["parity"], "flipped");
    EXPECT_NE(j["parity_convention"].get<std::string>().find("reversed"), std::string::npos);
    const CameraModel back = CameraModelFromJson(nlohmann::json::parse(j.dump()), "flipped.json");
    EXPECT_EQ(back.sensor.parity, Parity::kFlipped);
    EXPECT_EQ(ToJson(back), j);
    for (const Eigen::Vector2d& px : PixelGridPx(normal.sensor, 5, 4))
      EXPECT_EQ(back.DirectionFromPixel(px), Flipped(normal).DirectionFromPixel(px));
    nlohmann::json bad = j;
    bad["parity"] = "auto";
    try {
      CameraModelFromJson(bad, "bad.json");
      ADD_FAILURE() << "parity auto accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("parity"), std::string::npos) << e.what();
    }
    bad["parity"] = 1;
    EXPECT_THROW(CameraModelFromJson(bad, "bad.json"), InputError);
  }
}

}  // namespace
}  // namespace starcal::camera
