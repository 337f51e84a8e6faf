// Data preparation of the report against hand-computed values.
#include "starcal/report/report_data.h"

#include <gtest/gtest.h>

#include <cmath>

#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"

namespace starcal::report {
namespace {

TEST(CellGrid, CellsOfPixelsAndClamping) {
  // 256 x 192 px cells (SPEC section 1); the sensor spans [-0.5, 5119.5) x [-0.5, 3839.5) px.
  const CellGrid paper{5120, 3840, 20, 20};
  EXPECT_EQ(paper.CellColumn(255.4), 0);
  EXPECT_EQ(paper.CellColumn(255.5), 1);
  EXPECT_EQ(paper.CellRow(191.4), 0);
  EXPECT_EQ(paper.CellRow(191.5), 1);
  EXPECT_EQ(paper.CellColumn(5119.4), 19);
  EXPECT_EQ(paper.CellColumn(5120.3), 19);  // beyond the edge: last cell
  EXPECT_EQ(paper.CellColumn(-0.4), 0);
  EXPECT_EQ(paper.CellColumn(-7.0), 0);    // before the edge: first cell
  EXPECT_EQ(paper.CellIndex({255.5, 191.5}), 21);
  EXPECT_DOUBLE_EQ(paper.CellCentrePx(0, 0).x(), 127.5);
  EXPECT_DOUBLE_EQ(paper.CellCentrePx(19, 19).y(), 3839.5 - 96.0);
}

TEST(FillMap, CountsAndFillCoefficient) {
  const CellGrid grid{100, 50, 4, 2};  // 25 x 25 px cells
  const std::vector<Eigen::Vector2d> stars = {{0, 0},    {24.4, 24.4}, {25, 0},   {99.9, 49.9},
                                              {-0.4, 10}, {100.2, 10},  {NAN, 3}};
  const FillMap map = ComputeFillMap(stars, grid);
  const std::vector<int> expected = {3, 1, 0, 1, 0, 0, 0, 1};
  EXPECT_EQ(map.counts, expected);
  EXPECT_EQ(map.occupied_cells, 4);
  EXPECT_DOUBLE_EQ(map.fill_coefficient, 0.5);
  EXPECT_DOUBLE_EQ(ComputeFillMap({}, grid).fill_coefficient, 0.0);
  EXPECT_THROW(ComputeFillMap(stars, CellGrid{100, 50, 0, 2}), OptionsError);
}

TEST(FillMap, PaperGridOneStarPerCellIsFull) {
  const CellGrid grid{5120, 3840, 20, 20};
  std::vector<Eigen::Vector2d> stars;
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 20; ++c)
      if ((r + c) % 4 != 0) stars.push_back(grid.CellCentrePx(c, r));  // 300 of 400 cells
  EXPECT_DOUBLE_EQ(ComputeFillMap(stars, grid).fill_coefficient, 300.0 / 400.0);
}

TEST(BinVectors, MeanPerCell) {
  const CellGrid grid{100, 50, 2, 1};  // two 50 x 50 cells
  const std::vector<Eigen::Vector2d> px = {{10, 10}, {20, 40}, {30, 5}, {60, 10}};
  const std::vector<Eigen::Vector2d> res = {{1, 2}, {3, -2}, {-1, 3}, {0.5, 0.25}};
  const BinnedVectors b = BinVectors(px, res, grid);
  ASSERT_EQ(b.counts.size(), 2u);
  EXPECT_EQ(b.counts[0], 3);
  EXPECT_EQ(b.counts[1], 1);
  EXPECT_DOUBLE_EQ(b.mean_um[0].x(), 1.0);  // (1 + 3 - 1) / 3
  EXPECT_DOUBLE_EQ(b.mean_um[0].y(), 1.0);  // (2 - 2 + 3) / 3
  EXPECT_DOUBLE_EQ(b.mean_um[1].x(), 0.5);
  EXPECT_DOUBLE_EQ(b.mean_um[1].y(), 0.25);
  EXPECT_THROW(BinVectors(px, {{1, 1}}, grid), OptionsError);
}

TEST(ResidualRms, PerAxisConvention) {
  EXPECT_DOUBLE_EQ(ResidualRmsPerAxisUm({{3, 4}, {0, 0}}), 2.5);  // sqrt(25 / (2 * 2))
  EXPECT_TRUE(std::isnan(ResidualRmsPerAxisUm({})));
  const auto by_key = RmsPerAxisByKey({100, 1000, 100}, {{3, 4}, {1, 1}, {0, 0}});
  ASSERT_EQ(by_key.size(), 2u);
  EXPECT_DOUBLE_EQ(by_key.at(100), 2.5);
  EXPECT_DOUBLE_EQ(by_key.at(1000), 1.0);
}

TEST(FitLine, HandComputedLine) {
  const LineFit exact = FitLine({0, 1, 2, 3}, {2, 5, 8, 11});
  EXPECT_NEAR(exact.slope, 3.0, 1e-12);
  EXPECT_NEAR(exact.intercept, 2.0, 1e-12);
  EXPECT_NEAR(exact.correlation, 1.0, 1e-12);
  EXPECT_NEAR(exact.sigma_slope, 0.0, 1e-7);
  // x = 0..3, y = 0, 1, 1, 3: Sxx = 5, Sxy = 4.5, Syy = 4.75.
  const LineFit f = FitLine({0, 1, 2, 3}, {0, 1, 1, 3});
  EXPECT_NEAR(f.slope, 0.9, 1e-12);
  EXPECT_NEAR(f.intercept, -0.1, 1e-12);
  EXPECT_NEAR(f.correlation, 4.5 / std::sqrt(5 * 4.75), 1e-12);
  EXPECT_NEAR(f.sigma_slope, std::sqrt((4.75 - 0.9 * 4.5) / 2 / 5), 1e-12);
  EXPECT_EQ(f.n, 4);
  EXPECT_TRUE(std::isnan(FitLine({1, 2}, {1, 2}).slope));
  EXPECT_TRUE(std::isnan(FitLine({1, 1, 1}, {1, 2, 3}).slope));
}

TEST(DistortionSurface, PolynomialTermsOnTheGrid) {
  // Dx = 2 um * s^2, Dy = -1 um * t with (s, t) = (u, v) / R, R the half diagonal.
  const camera::SensorGeometry sensor{101, 51, 10.0};
  const int nt = camera::PolynomialDistortion::NumTerms(2);
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * nt);
  c[camera::PolynomialDistortion::TermIndex(2, 0)] = 2.0;
  c[nt + camera::PolynomialDistortion::TermIndex(0, 1)] = -1.0;
  const auto cam = camera::CameraModel::Polynomial(sensor, 50.0, {0, 0}, 2, c);
  const DistortionSurface s = EvaluateDistortion(cam, 3, 3);
  ASSERT_EQ(s.x_px.size(), 3u);
  EXPECT_DOUBLE_EQ(s.x_px[2], 100.0);
  EXPECT_DOUBLE_EQ(s.y_px[1], 25.0);
  const double radius_mm = 0.5 * 0.010 * std::sqrt(101.0 * 101.0 + 51.0 * 51.0);
  const double s_corner = -0.5 / radius_mm, t_corner = -0.25 / radius_mm;  // pixel (0, 0)
  EXPECT_NEAR(s.dx_um[0][0], 2.0 * s_corner * s_corner, 1e-9);
  EXPECT_NEAR(s.dy_um[0][0], -t_corner, 1e-9);
  EXPECT_NEAR(s.dx_um[1][1], 0.0, 1e-12);  // centre
  EXPECT_NEAR(s.dy_um[1][1], 0.0, 1e-12);
  EXPECT_NEAR(s.dx_um[2][2], 2.0 * s_corner * s_corner, 1e-9);  // even in s
  EXPECT_NEAR(s.dy_um[2][2], t_corner, 1e-9);                    // odd in t
  EXPECT_NEAR(s.max_abs_um, std::hypot(2.0 * s_corner * s_corner, t_corner), 1e-9);
}

}  // namespace
}  // namespace starcal::report
