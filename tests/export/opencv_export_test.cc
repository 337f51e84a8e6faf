// OpenCV export: the YAML is read back by a small parser here and checked with an independent
// implementation of OpenCV's equations (calib3d "Camera Calibration and 3D Reconstruction":
// projection with k1 k2 p1 p2 k3 [k4 k5 k6], undistortion by the fixed-point iteration of
// cv::undistortPoints), against the starcal model's pixel -> direction map.
#include "starcal/export/opencv_export.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <regex>
#include <sstream>

#include "export_test_cameras.h"

namespace starcal::exports {
namespace {

struct YamlCamera {
  int width = 0, height = 0;
  std::vector<double> k_matrix, dist;
  double fit_rms_px = NAN, fit_max_px = NAN, undistortion_max_px = NAN;
};

std::vector<double> Numbers(const std::string& list) {
  std::vector<double> v;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

// Reads the fields the test needs from the FileStorage text (flow lists "data: [ ... ]").
YamlCamera ParseYaml(const std::string& text) {
  YamlCamera c;
  EXPECT_EQ(text.rfind("%YAML:1.0\n---\n", 0), 0u);
  std::smatch m;
  EXPECT_TRUE(std::regex_search(text, m, std::regex("image_width: (\\d+)")));
  c.width = std::stoi(m[1]);
  EXPECT_TRUE(std::regex_search(text, m, std::regex("image_height: (\\d+)")));
  c.height = std::stoi(m[1]);
  EXPECT_TRUE(std::regex_search(text, m, std::regex("camera_matrix: !!opencv-matrix\\n   rows: 3\\n   cols: 3\\n   dt: d\\n   data: \\[([^\\]]*)\\]")));
  c.k_matrix = Numbers(m[1]);
  EXPECT_TRUE(std::regex_search(text, m, std::regex("distortion_coefficients: !!opencv-matrix\\n   rows: 1\\n   cols: (\\d+)\\n   dt: d\\n   data: \\[([^\\]]*)\\]")));
  c.dist = Numbers(m[2]);
  EXPECT_EQ(static_cast<int>(c.dist.size()), std::stoi(m[1]));
  EXPECT_TRUE(std::regex_search(text, m, std::regex("\\nfit_rms_px: (\\S+)")));
  c.fit_rms_px = std::stod(m[1]);
  EXPECT_TRUE(std::regex_search(text, m, std::regex("\\nfit_max_px: (\\S+)")));
  c.fit_max_px = std::stod(m[1]);
  EXPECT_TRUE(std::regex_search(text, m, std::regex("\\nundistortion_max_px: (\\S+)")));
  c.undistortion_max_px = std::stod(m[1]);
  return c;
}

// OpenCV projection of a normalised undistorted point (written from the OpenCV documentation).
Eigen::Vector2d Project(const YamlCamera& c, double x, double y) {
  std::vector<double> d = c.dist;
  d.resize(12, 0.0);
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4], k4 = d[5], k5 = d[6], k6 = d[7];
  const double s1 = d[8], s2 = d[9], s3 = d[10], s4 = d[11];
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r4;
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + s3 * r2 + s4 * r4;
  return {c.k_matrix[0] * xd + c.k_matrix[2], c.k_matrix[4] * yd + c.k_matrix[5]};
}

// cv::undistortPoints' scheme: x = (xd - tangential(x)) / radial(x), iterated (here to
// convergence, 200 iterations).
Eigen::Vector2d Undistort(const YamlCamera& c, const Eigen::Vector2d& px) {
  std::vector<double> d = c.dist;
  d.resize(12, 0.0);
  const double xd = (px.x() - c.k_matrix[2]) / c.k_matrix[0], yd = (px.y() - c.k_matrix[5]) / c.k_matrix[4];
  double x = xd, y = yd;
  for (int it = 0; it < 200; ++it) {
    const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    const double inv_radial = (1 + d[5] * r2 + d[6] * r4 + d[7] * r6) / (1 + d[0] * r2 + d[1] * r4 + d[4] * r6);
    const double dx = 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x) + d[8] * r2 + d[9] * r4;
    const double dy = d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y + d[10] * r2 + d[11] * r4;
    x = (xd - dx) * inv_radial;
    y = (yd - dy) * inv_radial;
  }
  return {x, y};
}

struct Errors {
  double projection_rms = 0, projection_max = 0, undistortion_max = 0;
};

// Independent measurement on random pixels (not the fit's or the check's grid).
Errors Measure(const YamlCamera& c, const camera::CameraModel& model) {
  Errors e;
  const double px_per_rad = model.focal_length_mm / model.sensor.pixel_pitch_mm();
  const auto pixels = testing::RandomPixels(model.sensor, 4000, 21);
  double sum = 0;
  for (const auto& px : pixels) {
    const Eigen::Vector3d dir = model.DirectionFromPixel(px);
    const double err = (Project(c, dir.x() / dir.z(), dir.y() / dir.z()) - px).norm();
    sum += err * err;
    e.projection_max = std::max(e.projection_max, err);
    const Eigen::Vector2d xn = Undistort(c, px);
    const Eigen::Vector3d ray = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
    e.undistortion_max = std::max(e.undistortion_max, std::atan2(ray.cross(dir).norm(), ray.dot(dir)) * px_per_rad);
  }
  e.projection_rms = std::sqrt(sum / pixels.size());
  return e;
}

TEST(OpenCvExport, PinholeGivesTheCameraMatrixAndZeroDistortion) {
  const camera::CameraModel pinhole =
      camera::CameraModel::Pinhole(testing::OgvtSensor(), 125.0, Eigen::Vector2d(0.064, -0.032));
  const YamlCamera c = ParseYaml(OpenCvYaml(FitOpenCvCamera(pinhole, OpenCvFitOptions()), "pinhole"));
  EXPECT_EQ(c.width, 5120);
  EXPECT_EQ(c.height, 3840);
  ASSERT_EQ(c.k_matrix.size(), 9u);
  EXPECT_NEAR(c.k_matrix[0], 125.0 / 0.0064, 1e-6);  // 19531.25 px
  EXPECT_NEAR(c.k_matrix[4], 125.0 / 0.0064, 1e-6);
  EXPECT_NEAR(c.k_matrix[2], 2559.5 + 10.0, 1e-8);   // centre + 0.064 mm / 6.4 um
  EXPECT_NEAR(c.k_matrix[5], 1919.5 - 5.0, 1e-8);
  EXPECT_EQ(c.k_matrix[8], 1.0);
  for (double k : c.dist) EXPECT_NEAR(k, 0.0, 1e-9);
  EXPECT_LT(c.fit_max_px, 1e-8);
}

TEST(OpenCvExport, BrownConradyLensFitsToMillipixels) {
  const camera::CameraModel model = testing::OgvtBrownConrady();
  const OpenCvCamera fit = FitOpenCvCamera(model, OpenCvFitOptions());
  const YamlCamera c = ParseYaml(OpenCvYaml(fit, "bc"));
  const Errors e = Measure(c, model);
  // The distortion itself is ~3.5 px at the corners; a radial+tangential OpenCV model
  // represents its inverse closely.
  EXPECT_LT(e.projection_max, 0.01);
  EXPECT_LT(e.projection_max, 1.02 * c.fit_max_px + 1e-6);  // the stated error holds
  EXPECT_NEAR(e.projection_rms, c.fit_rms_px, 0.1 * c.fit_rms_px + 1e-7);
  EXPECT_LT(e.undistortion_max, 1.02 * c.undistortion_max_px + 1e-6);
  std::printf("Brown-Conrady OG-VT: %s model, projection RMS %.3g px max %.3g px, undistortion max %.3g px\n",
              fit.rational ? "rational" : "standard", e.projection_rms, e.projection_max, e.undistortion_max);
}

TEST(OpenCvExport, PolynomialFieldStatedErrorHoldsAndRationalIsNoWorse) {
  const camera::CameraModel model = testing::OgvtPolynomial(5, 7, 3.0);
  for (OpenCvDistortion kind : {OpenCvDistortion::kStandard, OpenCvDistortion::kRational,
                                OpenCvDistortion::kThinPrism, OpenCvDistortion::kAuto}) {
    OpenCvFitOptions options;
    options.distortion = kind;
    const OpenCvCamera fit = FitOpenCvCamera(model, options);
    const YamlCamera c = ParseYaml(OpenCvYaml(fit, "poly"));
    EXPECT_EQ(static_cast<int>(c.dist.size()), fit.num_coefficients());
    const Errors e = Measure(c, model);
    EXPECT_LT(e.projection_max, 1.02 * c.fit_max_px + 1e-6);
    EXPECT_NEAR(e.projection_rms, c.fit_rms_px, 0.1 * c.fit_rms_px + 1e-7);
    EXPECT_LT(e.undistortion_max, 1.02 * c.undistortion_max_px + 1e-6);
    // Undistortion and projection errors are the same error seen from the two sides.
    EXPECT_NEAR(e.undistortion_max, e.projection_max, 0.2 * e.projection_max + 1e-6);
    std::printf("polynomial (3 um) kind %d: %s, projection RMS %.4f px max %.4f px, undistortion max %.4f px\n",
                static_cast<int>(kind), fit.thin_prism ? "thin-prism" : fit.rational ? "rational" : "standard",
                e.projection_rms,
                e.projection_max, e.undistortion_max);
  }
  // The fit explains most of the distortion: the error is far below the field itself.
  double max_distortion_px = 0;
  for (const auto& px : testing::RandomPixels(model.sensor, 2000, 5))
    max_distortion_px = std::max(max_distortion_px,
                                 model.DistortionMm(model.sensor.SensorMmFromPixel(px)).norm() / model.sensor.pixel_pitch_mm());
  const OpenCvCamera standard = FitOpenCvCamera(model, OpenCvFitOptions());
  EXPECT_LT(standard.fit_error.projection_max_px, max_distortion_px);
}

TEST(OpenCvExport, AutoPicksThinPrismForAPrismField) {
  // D = (3 um) (s^2 + t^2) along u and (-2 um) (s^2 + t^2) along v: a thin prism, which the
  // standard model can only approximate with its decentering terms.
  const int n = camera::PolynomialDistortion::NumTerms(2);
  Eigen::VectorXd full = Eigen::VectorXd::Zero(2 * n);
  full(camera::PolynomialDistortion::TermIndex(2, 0)) = full(camera::PolynomialDistortion::TermIndex(0, 2)) = 3.0;
  full(n + camera::PolynomialDistortion::TermIndex(2, 0)) = full(n + camera::PolynomialDistortion::TermIndex(0, 2)) = -2.0;
  const camera::CameraModel model =
      camera::CameraModel::Polynomial(testing::OgvtSensor(), 125.0, Eigen::Vector2d::Zero(), 2, full);
  OpenCvFitOptions options;
  options.distortion = OpenCvDistortion::kStandard;
  const OpenCvCamera standard = FitOpenCvCamera(model, options);
  const OpenCvCamera chosen = FitOpenCvCamera(model, OpenCvFitOptions());
  EXPECT_TRUE(chosen.thin_prism);
  EXPECT_LT(chosen.fit_error.projection_max_px, 0.5 * standard.fit_error.projection_max_px);
  const YamlCamera c = ParseYaml(OpenCvYaml(chosen, "prism"));
  ASSERT_EQ(c.dist.size(), 12u);
  const Errors e = Measure(c, model);
  EXPECT_LT(e.projection_max, 1.02 * c.fit_max_px + 1e-6);
  EXPECT_LT(e.undistortion_max, 1.02 * c.undistortion_max_px + 1e-6);
  std::printf("prism field: standard max %.4f px, thin-prism max %.2e px\n", standard.fit_error.projection_max_px,
              e.projection_max);
}

TEST(OpenCvExport, BadOptionsAreRejected) {
  OpenCvFitOptions options;
  options.fit_grid_cols = 3;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THROW(FitOpenCvCamera(testing::OgvtBrownConrady(), options), OptionsError);
}

// A flipped readout parity (camera/sensor_geometry.h) is carried by fx < 0: the YAML, evaluated
// by the independent OpenCV equations above, maps the pixels as the flipped starcal model does,
// and the mirrored pixel (W-1-x, y) of the normal camera's pixel to the same ray.
TEST(OpenCvExport, FlippedParityIsANegativeFxAndMapsPixelsLikeTheModel) {
  const camera::CameraModel normal = testing::OgvtBrownConrady();
  camera::CameraModel flipped = normal;
  flipped.sensor.parity = Parity::kFlipped;
  OpenCvFitOptions standard;  // the 5-coefficient model, as auto picks for this lens (and fast)
  standard.distortion = OpenCvDistortion::kStandard;
  const OpenCvCamera fit = FitOpenCvCamera(flipped, standard);
  const std::string yaml = OpenCvYaml(fit, "flipped");
  EXPECT_NE(yaml.find("parity flipped"), std::string::npos);
  const YamlCamera c = ParseYaml(yaml);
  const YamlCamera n = ParseYaml(OpenCvYaml(FitOpenCvCamera(normal, standard), "normal"));
  EXPECT_LT(c.k_matrix[0], 0.0);
  EXPECT_GT(c.k_matrix[4], 0.0);
  EXPECT_NEAR(c.k_matrix[0], -n.k_matrix[0], 1e-6 * n.k_matrix[0]);
  EXPECT_NEAR(c.k_matrix[2], 5119.0 - n.k_matrix[2], 1e-6);
  const Errors e = Measure(c, flipped);
  EXPECT_LT(e.projection_max, 0.01);
  EXPECT_LT(e.projection_max, 1.02 * c.fit_max_px + 1e-6);
  EXPECT_LT(e.undistortion_max, 1.02 * c.undistortion_max_px + 1e-6);
  // (The normal camera on the same, unmirrored, random pixels: a different sample of its field.)
  const Errors same = Measure(n, normal);
  std::printf("flipped Brown-Conrady: fx %.3f px, projection max %.3g px (normal %.3g px)\n", c.k_matrix[0],
              e.projection_max, same.projection_max);
}

}  // namespace
}  // namespace starcal::exports
