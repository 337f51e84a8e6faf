#include "starcal/catalog/sky_index.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "starcal/catalog/catalog.h"
#include "starcal/core/units.h"

namespace starcal::catalog {
namespace {

std::vector<Eigen::Vector3d> RandomUnits(size_t n, std::mt19937_64* rng) {
  std::normal_distribution<double> normal;
  std::vector<Eigen::Vector3d> units(n);
  for (auto& u : units) u = Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)).normalized();
  return units;
}

std::vector<uint32_t> BruteForce(const std::vector<Eigen::Vector3d>& units,
                                 const Eigen::Vector3d& center, double radius_rad) {
  std::vector<uint32_t> hits;
  for (size_t i = 0; i < units.size(); ++i) {
    // Angle by atan2 of cross and dot: accurate at all separations.
    const double angle = std::atan2(units[i].cross(center).norm(), units[i].dot(center));
    if (angle <= radius_rad) hits.push_back(static_cast<uint32_t>(i));
  }
  return hits;
}

// Stars within 1e-12 rad of the rim may legitimately differ between the two methods.
size_t CountNearRim(const std::vector<Eigen::Vector3d>& units, const Eigen::Vector3d& center,
                    double radius_rad) {
  size_t n = 0;
  for (const auto& u : units) {
    if (std::fabs(std::atan2(u.cross(center).norm(), u.dot(center)) - radius_rad) < 1e-12) ++n;
  }
  return n;
}

TEST(SkyIndex, ConeQueryEqualsBruteForceOnRandomCentres) {
  std::mt19937_64 rng(20240611);
  const auto units = RandomUnits(120000, &rng);
  const SkyIndex index(units);
  ASSERT_EQ(index.size(), units.size());
  const auto centres = RandomUnits(300, &rng);
  std::uniform_real_distribution<double> radius_deg(0.0, 30.0);
  size_t total_hits = 0;
  for (size_t k = 0; k < centres.size(); ++k) {
    const double radius = radius_deg(rng) * kDegToRad;
    const auto expected = BruteForce(units, centres[k], radius);
    if (CountNearRim(units, centres[k], radius) > 0) continue;
    EXPECT_EQ(index.QueryCone(centres[k], radius), expected) << "centre " << k;
    total_hits += expected.size();
  }
  EXPECT_GT(total_hits, 100000u);  // the comparison really covered many stars
}

TEST(SkyIndex, PolesRaWrapAndLargeRadii) {
  std::mt19937_64 rng(7);
  const auto units = RandomUnits(20000, &rng);
  const SkyIndex index(units);
  const std::vector<Eigen::Vector3d> centres = {
      {0, 0, 1},        {0, 0, -1},      {1, 0, 0},
      {1, -1e-6, 0.2},  {1, 1e-6, -0.2}, Eigen::Vector3d(1, 0, 5).normalized(),
      {0.01, 0.0, -0.9}};
  for (const auto& c : centres) {
    for (double radius_deg : {0.0, 0.5, 3.0, 12.0, 45.0, 89.0, 95.0, 170.0, 180.0}) {
      const Eigen::Vector3d center = c.normalized();
      const double radius = radius_deg * kDegToRad;
      if (CountNearRim(units, center, radius) > 0) continue;
      EXPECT_EQ(index.QueryCone(c, radius), BruteForce(units, center, radius))
          << c.transpose() << " r=" << radius_deg;
    }
  }
  EXPECT_TRUE(index.QueryCone({1, 0, 0}, -0.1).empty());
  EXPECT_EQ(index.QueryCone({0, 1, 0}, kPi).size(), units.size());
}

TEST(SkyIndex, FindsAStarExactlyAtTheCentre) {
  std::vector<Eigen::Vector3d> units = {Eigen::Vector3d(0.3, -0.4, 0.5).normalized(), {0, 0, 1}};
  const SkyIndex index(units);
  EXPECT_EQ(index.QueryCone(units[0], 0.0), std::vector<uint32_t>({0}));
}

// Regression (fuzz_pattern_database): a NaN vector made the band index a NaN cast to an
// integer (undefined behaviour) and the RA sort compare NaNs. Now it is indexed, never found,
// and the finite vectors are found as without it; a NaN or infinite centre finds nothing.
TEST(SkyIndex, NonFiniteVectorsAndCentresFindNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::mt19937_64 rng(5);
  std::vector<Eigen::Vector3d> units = RandomUnits(200, &rng);
  const Eigen::Vector3d center = units[7];
  const std::vector<uint32_t> expected = BruteForce(units, center, 0.5);
  ASSERT_GT(expected.size(), 5u);
  units.insert(units.begin(), Eigen::Vector3d(nan, 0.0, 1.0));
  units.push_back(Eigen::Vector3d(inf, 1.0, 0.0));
  const SkyIndex index(units);
  std::vector<uint32_t> found = index.QueryCone(center, 0.5);
  for (uint32_t& i : found) --i;  // indices after the NaN vector inserted at 0
  EXPECT_EQ(found, expected);
  EXPECT_EQ(index.QueryCone(center, kPi).size(), units.size() - 2);  // the whole sky but the two
  EXPECT_TRUE(index.QueryCone(Eigen::Vector3d(nan, 0, 1), 0.5).empty());
  EXPECT_TRUE(index.QueryCone(Eigen::Vector3d(0, inf, 1), 0.5).empty());
}

TEST(UnitVectorIcrs, MatchesRaDecDefinition) {
  CatalogStar star;
  star.ra_rad = 30.0 * kDegToRad;
  star.dec_rad = 60.0 * kDegToRad;
  const Eigen::Vector3d u = UnitVectorIcrs(star);
  EXPECT_NEAR(u.x(), 0.5 * std::sqrt(3.0) / 2.0, 1e-15);
  EXPECT_NEAR(u.y(), 0.5 * 0.5, 1e-15);
  EXPECT_NEAR(u.z(), std::sqrt(3.0) / 2.0, 1e-15);
}

}  // namespace
}  // namespace starcal::catalog
