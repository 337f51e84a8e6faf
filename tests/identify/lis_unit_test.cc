// Unit tests of lost-in-space identification on a random uniform sky and analytic cases.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "lis_campaign.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/identify/lis_verify.h"
#include "starcal/identify/pattern_geometry.h"

namespace starcal::identify::testing {
namespace {

// A dense random sky (about 35,000 stars to V = 8) and its database for the small camera.
struct RandomSkyFixture {
  std::vector<catalog::CatalogStar> stars = RandomUniformSky(35000, 8.0, 7);
  PatternDatabase db;
  RandomSkyFixture() {
    const LisCamera c = SmallCamera();
    PatternDatabaseOptions o = PatternDatabaseOptionsForCamera(
        c.width_px, c.height_px, c.pixel_pitch_um, c.focal_length_mm, c.focal_tolerance);
    o.max_magnitude = 7.0;
    db = BuildPatternDatabase(stars, o);
  }
};
const RandomSkyFixture& RandomSky() {
  static const RandomSkyFixture fixture;
  return fixture;
}

std::array<Eigen::Vector3d, kPatternStars> SmallPattern() {
  return {UnitVectorFromRaDec(0.10, 0.20), UnitVectorFromRaDec(0.13, 0.21),
          UnitVectorFromRaDec(0.11, 0.25), UnitVectorFromRaDec(0.15, 0.18)};
}

TEST(LisGeometry, RatiosOfASmallSquareAreThoseOfThePlaneSquare) {
  // Four points on a 1-degree square around the +X axis: sides a, diagonals a*sqrt(2).
  const double a = 0.5 * kDegToRad;
  std::array<Eigen::Vector3d, kPatternStars> v = {
      Eigen::Vector3d(1, -a, -a).normalized(), Eigen::Vector3d(1, a, -a).normalized(),
      Eigen::Vector3d(1, a, a).normalized(), Eigen::Vector3d(1, -a, a).normalized()};
  const PatternShape s = ShapeOfPattern(v);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(s.ratios[k], 1.0 / std::sqrt(2.0), 1e-4);
  EXPECT_NEAR(s.ratios[4], 1.0, 1e-9);
  // Diagonal: cos = ((1, -a, -a) . (1, a, a)) / (1 + 2 a^2).
  EXPECT_NEAR(s.edges_rad[5], std::acos((1 - 2 * a * a) / (1 + 2 * a * a)), 1e-9);
}

TEST(LisGeometry, ShapeIsInvariantUnderRotationAndMirror) {
  const auto v = SmallPattern();
  const PatternShape s0 = ShapeOfPattern(v);
  const Eigen::Matrix3d r = QuaternionFromRotationVector(Eigen::Vector3d(0.3, -1.1, 2.0)).toRotationMatrix();
  std::array<Eigen::Vector3d, kPatternStars> rotated, mirrored;
  for (int i = 0; i < kPatternStars; ++i) {
    rotated[i] = r * v[i];
    mirrored[i] = Eigen::Vector3d(-v[i].x(), v[i].y(), v[i].z());
  }
  const PatternShape s1 = ShapeOfPattern(rotated), s2 = ShapeOfPattern(mirrored);
  for (int k = 0; k < kPatternRatios; ++k) {
    EXPECT_NEAR(s1.ratios[k], s0.ratios[k], 1e-12);
    EXPECT_NEAR(s2.ratios[k], s0.ratios[k], 1e-12);
  }
}

TEST(LisGeometry, BestCorrespondenceRecoversAPermutation) {
  const auto v = SmallPattern();
  const std::array<int, kPatternStars> perm = {2, 0, 3, 1};
  std::array<Eigen::Vector3d, kPatternStars> shuffled;
  for (int i = 0; i < kPatternStars; ++i) shuffled[perm[i]] = v[i];
  std::array<int, kPatternStars> order;
  EXPECT_LT(BestCorrespondence(v, shuffled, &order), 1e-12);
  for (int i = 0; i < kPatternStars; ++i) EXPECT_EQ(order[i], perm[i]);
}

TEST(LisVerify, BinomialUpperTailMatchesDirectSums) {
  EXPECT_NEAR(BinomialUpperTail(10, 8, 0.5), 56.0 / 1024.0, 1e-12);  // C(10,8)+C(10,9)+C(10,10)
  EXPECT_NEAR(BinomialUpperTail(5, 1, 0.2), 1.0 - std::pow(0.8, 5), 1e-12);
  EXPECT_DOUBLE_EQ(BinomialUpperTail(5, 0, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(BinomialUpperTail(5, 6, 0.2), 0.0);
  EXPECT_NEAR(BinomialUpperTail(300, 20, 0.003), 1.0e-15, 1.0e-15);  // Poisson-like tail: tiny
}

TEST(LisOptions, InvalidValuesAreRejectedWithAReason) {
  std::string why;
  LisCamera camera = SmallCamera();
  EXPECT_TRUE(camera.IsValid(&why)) << why;
  camera.focal_length_mm = -1;
  EXPECT_FALSE(camera.IsValid(&why));
  EXPECT_NE(why.find("focal_length_mm"), std::string::npos);
  LisOptions options;
  options.min_matches = 2;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_THROW(IdentifyLostInSpace({}, SmallCamera(), RandomSky().db, options), OptionsError);
  PatternDatabaseOptions db_options;
  db_options.pattern_stars_per_field = 3;
  EXPECT_FALSE(db_options.IsValid(&why));
  EXPECT_THROW(BuildPatternDatabase(RandomSky().stars, db_options), OptionsError);
}

TEST(LisOptions, FocalRangeFromFieldOfView) {
  LisCamera camera = SmallCamera();
  SetFocalRangeFromHorizontalFov(10.0, 13.0, &camera);
  const double half_width_mm = 0.5 * 1024 * 6.9e-3;
  const double f_long = half_width_mm / std::tan(5.0 * kDegToRad);
  const double f_short = half_width_mm / std::tan(6.5 * kDegToRad);
  EXPECT_NEAR(camera.MaxFocalMm(), f_long, 1e-9);
  EXPECT_NEAR(camera.MinFocalMm(), f_short, 1e-9);
}

TEST(LisIdentify, RandomSkyFramesAreIdentifiedAndNeverWrong) {
  FrameNoise noise;
  noise.max_magnitude = 8.0;
  const CampaignStats s =
      RunCampaign(RandomSky().stars, SmallCamera(), RandomSky().db, LisOptions(), noise, 0.09, 100, 11);
  std::printf("random sky: %d/%d, wrong %d, median %.2f ms\n", s.identified, s.frames, s.wrong,
              s.PercentileMs(0.5));
  EXPECT_GE(s.identified, 99);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_LE(s.wrong_matches, s.matches / 100);
}

TEST(LisIdentify, FlippedParityIsFoundByAutoAndRejectedByNormal) {
  std::mt19937 rng(5);
  FrameNoise noise;
  noise.max_magnitude = 8.0;
  noise.flipped = true;
  noise.focal_error_fraction = -0.06;
  noise.radial_distortion_px = 3.0;
  const Eigen::Quaterniond truth = RandomAttitude(&rng);
  LisCamera camera = SmallCamera();
  const SimulatedFrame frame = SimulateFrame(RandomSky().stars, camera, truth, noise, 2025.0, &rng);
  const LisResult automatic = IdentifyLostInSpace(frame.detections, camera, RandomSky().db);
  ASSERT_TRUE(automatic.identified()) << automatic.reason;
  EXPECT_EQ(automatic.parity, Parity::kFlipped);
  // Mirrored X: cam_from_icrs describes the mirrored camera frame; the boresight is +Z still.
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_LT(AngleBetween(automatic.cam_from_icrs.inverse() * z, truth.inverse() * z) * kRadToArcsec, 120.0);
  EXPECT_NEAR(automatic.focal_length_mm / frame.focal_length_mm, 1.0, 0.01);
  camera.parity = Parity::kNormal;
  const LisResult normal = IdentifyLostInSpace(frame.detections, camera, RandomSky().db);
  EXPECT_FALSE(normal.identified());
  EXPECT_FALSE(normal.reason.empty());
}

TEST(LisIdentify, BadInputGivesAReasonAndNoAnswer) {
  const LisCamera camera = SmallCamera();
  const LisResult empty = IdentifyLostInSpace({}, camera, RandomSky().db);
  EXPECT_EQ(empty.status, LisStatus::kTooFewDetections);
  EXPECT_NE(empty.reason.find("0 usable"), std::string::npos);

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<detect::Detection> all_false(150);
  for (detect::Detection& d : all_false) {
    d.x_px = u(rng) * 1023;
    d.y_px = u(rng) * 767;
    d.flux = u(rng);
  }
  const LisResult noise_only = IdentifyLostInSpace(all_false, camera, RandomSky().db);
  EXPECT_FALSE(noise_only.identified());
  EXPECT_FALSE(noise_only.reason.empty());

  // A catalogue of 40 stars over the whole sky: fields hold fewer than 4 stars.
  PatternDatabaseOptions o = PatternDatabaseOptionsForCamera(1024, 768, 6.9, 35.0, 0.1);
  const PatternDatabase sparse = BuildPatternDatabase(RandomUniformSky(40, 6.0, 1), o);
  const LisResult no_patterns = IdentifyLostInSpace(all_false, camera, sparse);
  EXPECT_FALSE(no_patterns.identified());
  EXPECT_NE(no_patterns.reason.find("too sparse"), std::string::npos);
}

TEST(LisDatabase, SaveLoadRoundTripGivesTheSameIdentification) {
  const std::string path = std::string(STARCAL_BINARY_DIR) + "/lis_unit_test.lisdb";
  RandomSky().db.Save(path);
  const PatternDatabase loaded = PatternDatabase::Load(path);
  ASSERT_EQ(loaded.stars().size(), RandomSky().db.stars().size());
  ASSERT_EQ(loaded.patterns().size(), RandomSky().db.patterns().size());
  EXPECT_EQ(loaded.patterns()[17].key, RandomSky().db.patterns()[17].key);
  std::mt19937 rng(9);
  FrameNoise noise;
  noise.max_magnitude = 8.0;
  const SimulatedFrame frame =
      SimulateFrame(RandomSky().stars, SmallCamera(), RandomAttitude(&rng), noise, 2025.0, &rng);
  const LisResult a = IdentifyLostInSpace(frame.detections, SmallCamera(), RandomSky().db);
  const LisResult b = IdentifyLostInSpace(frame.detections, SmallCamera(), loaded);
  ASSERT_TRUE(a.identified()) << a.reason;
  ASSERT_TRUE(b.identified()) << b.reason;
  EXPECT_LT(a.cam_from_icrs.angularDistance(b.cam_from_icrs), 1e-12);
  EXPECT_EQ(a.matches.size(), b.matches.size());

  WriteFileAtomic(path, "not a database");
  EXPECT_THROW(PatternDatabase::Load(path), InputError);
}

// Regression (fuzz_pattern_database): a database whose checksum holds but whose star is not a
// unit vector (a NaN here) crashed the sky index (UBSan: NaN cast to an integer); it is refused.
TEST(LisDatabase, LoadRefusesAStarThatIsNotAUnitVector) {
  const std::string path = std::string(STARCAL_BINARY_DIR) + "/lis_unit_test_nan_star.lisdb";
  PatternDatabaseOptions o = PatternDatabaseOptionsForCamera(1024, 768, 6.9, 35.0, 0.1);
  const PatternDatabase db = BuildPatternDatabase(RandomUniformSky(400, 6.0, 3), o);
  db.Save(path);
  std::string bytes = ReadFile(path);
  // Layout (pattern_database_io.cc): magic 8, version 4, options 6 x 8 + 4, star count 8, then
  // star 0's x, y, z doubles; the file ends with "xxh3_64:<16 hex>" of what precedes it.
  const size_t star0_y = 8 + 4 + 6 * 8 + 4 + 8 + 8;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(&bytes[star0_y], &nan, sizeof nan);
  bytes.resize(bytes.size() - 24);
  bytes += BytesChecksum(bytes);
  WriteFileAtomic(path, bytes);
  try {
    PatternDatabase::Load(path);
    ADD_FAILURE() << "a NaN star was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("star 0: direction is not a unit vector"), std::string::npos) << e.what();
  }
  // The same file with the star's own y restored loads.
  const double y = db.stars()[0].icrs_unit.y();
  bytes.resize(bytes.size() - 24);
  std::memcpy(&bytes[star0_y], &y, sizeof y);
  bytes += BytesChecksum(bytes);
  WriteFileAtomic(path, bytes);
  EXPECT_EQ(PatternDatabase::Load(path).stars().size(), db.stars().size());
}

}  // namespace
}  // namespace starcal::identify::testing
