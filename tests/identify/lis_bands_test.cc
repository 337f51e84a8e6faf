// Scale bands and the pattern-database cache (identify/pattern_bands.h), and identification
// with a focal range instead of a nominal focal length, on a random uniform sky.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "lis_campaign.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"
#include "starcal/identify/pattern_bands.h"

namespace starcal::identify::testing {
namespace {

namespace fs = std::filesystem;

const std::vector<catalog::CatalogStar>& Sky() {
  static const auto stars = RandomUniformSky(40000, 8.0, 21);
  return stars;
}

TEST(LisBands, LadderCoversTheFieldsWithDeeperStarsForNarrowerBands) {
  const std::vector<PatternDatabaseOptions> ladder = PatternBandLadder(Sky(), 10.0, 40.0);
  ASSERT_GE(ladder.size(), 3u);
  // First band not wider than the narrowest field, the next one wider; same at the wide end.
  EXPECT_LE(ladder.front().pattern_fov_deg, 10.0);
  EXPECT_GT(ladder.front().pattern_fov_deg * 1.5, 10.0);
  EXPECT_LE(ladder.back().pattern_fov_deg, 40.0);
  EXPECT_GT(ladder.back().pattern_fov_deg * 1.5, 40.0);
  for (size_t k = 1; k < ladder.size(); ++k) {
    EXPECT_NEAR(ladder[k].pattern_fov_deg / ladder[k - 1].pattern_fov_deg, 1.5, 1e-9);
    EXPECT_LT(ladder[k].max_magnitude, ladder[k - 1].max_magnitude);
  }
  // Depth: about 30 stars in an average field (N(<m) of the uniform sky is known exactly).
  for (const PatternDatabaseOptions& o : ladder) {
    const double field_sr = 2.0 * kPi * (1.0 - std::cos(0.5 * o.pattern_fov_deg * kDegToRad));
    int brighter = 0;
    for (const auto& s : Sky()) brighter += s.v_mag <= o.max_magnitude;
    EXPECT_NEAR(brighter * field_sr / (4.0 * kPi), 30.0, 1.0) << o.pattern_fov_deg;
  }
}

TEST(LisBands, CacheFileIsReusedAndADamagedOneRebuiltWithAWarning) {
  const fs::path dir = fs::temp_directory_path() / ("starcal_lis_cache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  PatternDatabaseOptions o = PatternBandLadder(Sky(), 20.0, 20.0).front();
  std::vector<std::string> warnings;
  bool cached = true;
  const PatternDatabase built = LoadOrBuildPatternDatabase(Sky(), o, dir.string(), &warnings, &cached);
  EXPECT_FALSE(cached);
  EXPECT_TRUE(warnings.empty());
  const std::string path = PatternDatabaseCachePath(dir.string(), PatternDatabaseCacheKey(Sky(), o));
  ASSERT_TRUE(fs::is_regular_file(path));
  const PatternDatabase reused = LoadOrBuildPatternDatabase(Sky(), o, dir.string(), &warnings, &cached);
  EXPECT_TRUE(cached);
  EXPECT_TRUE(warnings.empty());
  ASSERT_EQ(reused.patterns().size(), built.patterns().size());
  ASSERT_EQ(reused.stars().size(), built.stars().size());
  for (size_t i = 0; i < built.patterns().size(); i += 97) {
    EXPECT_EQ(reused.patterns()[i].key, built.patterns()[i].key);
    EXPECT_EQ(reused.patterns()[i].stars, built.patterns()[i].stars);
  }
  // Other content (another catalogue, other options) -> another key.
  PatternDatabaseOptions deeper = o;
  deeper.max_magnitude += 0.1;
  EXPECT_NE(PatternDatabaseCacheKey(Sky(), deeper), PatternDatabaseCacheKey(Sky(), o));
  std::vector<catalog::CatalogStar> moved = Sky();
  moved[123].ra_rad += 1e-9;
  EXPECT_NE(PatternDatabaseCacheKey(moved, o), PatternDatabaseCacheKey(Sky(), o));
  // One flipped byte in the middle: refused by the checksum, rebuilt, rewritten.
  std::string bytes = ReadFile(path);
  bytes[bytes.size() / 2] ^= 0x20;
  WriteFileAtomic(path, bytes);
  EXPECT_THROW(PatternDatabase::Load(path), InputError);
  const PatternDatabase rebuilt = LoadOrBuildPatternDatabase(Sky(), o, dir.string(), &warnings, &cached);
  EXPECT_FALSE(cached);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("checksum"), std::string::npos) << warnings[0];
  EXPECT_EQ(rebuilt.patterns().size(), built.patterns().size());
  EXPECT_NO_THROW(PatternDatabase::Load(path));
  // Truncated: the same.
  bytes = ReadFile(path);
  WriteFileAtomic(path, bytes.substr(0, bytes.size() / 3));
  warnings.clear();
  LoadOrBuildPatternDatabase(Sky(), o, dir.string(), &warnings, &cached);
  EXPECT_FALSE(cached);
  EXPECT_EQ(warnings.size(), 1u);
  fs::remove_all(dir);
}

// Frames of a 1024 x 768 camera at f = 25 mm (16 deg wide), identified knowing only that the
// field is 8..30 deg wide (f 13..50 mm): every frame identified with the true attitude and f.
TEST(LisBands, FocalRangeSearchFindsTheFocalLengthOverTheBands) {
  LisCamera truth = SmallCamera();
  truth.focal_length_mm = 25.0;
  LisCamera search = truth;
  search.focal_length_mm = 0.0;
  SetFocalRangeFromHorizontalFov(8.0, 30.0, &search);
  const double half_short_mm = 0.5 * 768 * 6.9e-3;
  const double min_fov = 2.0 * std::atan(half_short_mm / search.focal_max_mm) * kRadToDeg;
  const double max_fov = 2.0 * std::atan(half_short_mm / search.focal_min_mm) * kRadToDeg;
  std::vector<PatternDatabase> bands;
  for (const PatternDatabaseOptions& o : PatternBandLadder(Sky(), min_fov, max_fov))
    bands.push_back(BuildPatternDatabase(Sky(), o));
  ASSERT_GE(bands.size(), 3u);
  std::vector<const PatternDatabase*> view;
  for (const PatternDatabase& b : bands) view.push_back(&b);
  FrameNoise noise;
  noise.max_magnitude = 8.0;
  const CampaignStats s = RunCampaign(Sky(), truth, search, view, LisOptions(), noise, 0.0, 60, 31, 2025.0);
  std::printf("focal range 8..30 deg: %d/%d identified, %d wrong, median %.2f ms, p99 %.1f ms, max f error %.4f\n",
              s.identified, s.frames, s.wrong, s.PercentileMs(0.5), s.PercentileMs(0.99),
              s.max_focal_error_fraction);
  for (const auto& f : s.failures) std::printf("  %s\n", f.c_str());
  EXPECT_GE(s.identified, 59);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_LT(s.max_focal_error_fraction, 0.004);

  // The same frames as a series (IdentifyLostInSpaceNearFocal after the first identified one):
  // the same identifications, nearly all within +-2 % of the first f, with far fewer lookups.
  const CampaignStats series =
      RunCampaign(Sky(), truth, search, view, LisOptions(), noise, 0.0, 60, 31, 2025.0, true);
  std::printf("as a series: %d/%d identified (%d within the prior), %d wrong, %ld lookups against %ld\n",
              series.identified, series.frames, series.within_focal_prior, series.wrong, series.lookups, s.lookups);
  EXPECT_EQ(series.identified, s.identified);
  EXPECT_EQ(series.wrong, 0);
  EXPECT_GE(series.within_focal_prior, series.identified - 2);
  EXPECT_LT(series.lookups, s.lookups / 3);
  EXPECT_LT(series.max_focal_error_fraction, 0.004);
  // A prior 40 % off: nothing within its range, so the whole range is searched and found.
  std::mt19937 rng(5);
  const SimulatedFrame frame = SimulateFrame(Sky(), truth, RandomAttitude(&rng), noise, 2025.0, &rng);
  const LisResult wrong_prior = IdentifyLostInSpaceNearFocal(frame.detections, search, view, LisOptions(), 35.0);
  EXPECT_TRUE(wrong_prior.identified()) << wrong_prior.reason;
  EXPECT_FALSE(wrong_prior.within_focal_prior);
  EXPECT_NEAR(wrong_prior.focal_length_mm, 25.0, 0.1);
  const LisResult right_prior = IdentifyLostInSpaceNearFocal(frame.detections, search, view, LisOptions(), 25.1);
  EXPECT_TRUE(right_prior.within_focal_prior);
  EXPECT_NEAR(right_prior.focal_length_mm, 25.0, 0.1);
  EXPECT_THROW(IdentifyLostInSpaceNearFocal(frame.detections, search, view, LisOptions(), -1.0), OptionsError);
}

// The budget is counted: a frame that cannot be identified stops at exactly max_lookups,
// whatever the machine's load.
TEST(LisBands, BudgetIsCountedInLookups) {
  LisCamera search = SmallCamera();
  search.focal_length_mm = 0.0;
  SetFocalRangeFromHorizontalFov(8.0, 30.0, &search);
  const PatternDatabase db = BuildPatternDatabase(Sky(), PatternBandLadder(Sky(), 10.0, 10.0).front());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<detect::Detection> noise_only(40);
  for (auto& d : noise_only) d.x_px = 1023 * uniform(rng), d.y_px = 767 * uniform(rng), d.flux = uniform(rng);
  LisOptions options;
  options.max_lookups = 500;
  const LisResult a = IdentifyLostInSpace(noise_only, search, db, options);
  const LisResult b = IdentifyLostInSpace(noise_only, search, db, options);
  EXPECT_EQ(a.status, LisStatus::kBudgetExhausted) << a.reason;
  EXPECT_EQ(a.lookups, 500);
  EXPECT_EQ(b.lookups, a.lookups);
  EXPECT_EQ(b.hypotheses_tried, a.hypotheses_tried);
  EXPECT_EQ(b.patterns_tried, a.patterns_tried);
}

}  // namespace
}  // namespace starcal::identify::testing
