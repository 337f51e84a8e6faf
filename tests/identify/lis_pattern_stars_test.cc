// Pattern stars chosen for being stars (identify/pattern_candidates.h, issue 16): frames whose
// brightest detections are wide blobs (lit foliage, the Moon's glare) brighter than every star.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lis_sky_helper.h"
#include "starcal/core/units.h"
#include "starcal/identify/pattern_candidates.h"

namespace starcal::identify::testing {
namespace {

// Star-like shape for every simulated point source: FWHM 2.2 px +-5 %, SNR from the flux
// (a V = 8 star at SNR 75, V = 4 at 475).
void GiveStarShapes(std::vector<detect::Detection>* detections, std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (detect::Detection& d : *detections) {
    d.fwhm_px = 2.2 * (1.0 + 0.05 * normal(*rng));
    d.snr = 3000.0 * std::sqrt(d.flux / 1e6);
  }
}

// `count` extended blobs (FWHM 6-20 px), each 2-20 x brighter than the brightest star, at random
// places; every other one flagged kFlagNotStar (the classifier's verdict), the rest unflagged
// (a detections CSV written without the classification): only the FWHM locus tells them apart.
void AddBrightBlobs(int count, int width_px, int height_px, std::vector<detect::Detection>* detections,
                    std::mt19937* rng) {
  double brightest = 0.0;
  for (const detect::Detection& d : *detections) brightest = std::max(brightest, d.flux);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int k = 0; k < count; ++k) {
    detect::Detection d;
    d.x_px = uniform(*rng) * (width_px - 1);
    d.y_px = uniform(*rng) * (height_px - 1);
    d.flux = brightest * (2.0 + 18.0 * uniform(*rng));
    d.fwhm_px = 6.0 + 14.0 * uniform(*rng);
    d.snr = 3000.0 * std::sqrt(d.flux / 1e6);
    d.flags = k % 2 ? detect::kFlagNotStar : detect::kFlagNone;
    detections->push_back(d);
  }
}

// The same detections as a flux-only CSV would give them (no SNR, FWHM, flags): the order is then
// by flux alone, the brightest-first selection this file replaces.
std::vector<detect::Detection> FluxOnly(std::vector<detect::Detection> detections) {
  for (detect::Detection& d : detections) {
    d.snr = d.fwhm_px = std::nan("");
    d.flags = detect::kFlagNone;
  }
  return detections;
}

std::vector<int> AllIndices(size_t n) {
  std::vector<int> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<int>(i);
  return v;
}

TEST(LisPatternStars, StellarLocusIsTheModeNotTheMedian) {
  // 40 stars at 2.2 px and 50 blobs spread over 6-20 px: the median of all is a blob's width.
  std::mt19937 rng(3);
  std::vector<detect::Detection> d(40);
  for (auto& s : d) s.flux = 1000.0;
  GiveStarShapes(&d, &rng);
  AddBrightBlobs(50, 1024, 768, &d, &rng);
  std::vector<double> widths;
  for (const auto& s : d) widths.push_back(s.fwhm_px);
  std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
  ASSERT_GT(widths[widths.size() / 2], 5.0);
  const double locus = StellarLocusFwhm(d, AllIndices(d.size()));
  EXPECT_NEAR(locus, 2.2, 0.1);
  // Pattern candidates: the 40 stars only, by flux; no blob among them.
  const std::vector<int> chosen = PatternCandidates(d, AllIndices(d.size()), 64);
  EXPECT_EQ(chosen.size(), 40u);
  for (int i : chosen) EXPECT_LT(i, 40);
  // Too few high-SNR detections: no locus, and then order by flux alone.
  std::vector<detect::Detection> few(d.begin(), d.begin() + 4);
  EXPECT_TRUE(std::isnan(StellarLocusFwhm(few, AllIndices(few.size()))));
}

TEST(LisPatternStars, RanksFlagsAndShapes) {
  detect::Detection star;
  star.flux = 1.0, star.snr = 200.0, star.fwhm_px = 2.3;
  EXPECT_EQ(RankPatternStar(star, 2.2), PatternRank::kStar);
  detect::Detection wide = star;
  wide.fwhm_px = 4.0;  // ratio 1.8: off the locus at SNR 200
  EXPECT_EQ(RankPatternStar(wide, 2.2), PatternRank::kExcluded);
  EXPECT_EQ(RankPatternStar(wide, std::nan("")), PatternRank::kStar);  // no locus: no shape test
  detect::Detection saturated = wide;
  saturated.flags = detect::kFlagSaturated;  // a saturated star is wider than the PSF
  EXPECT_EQ(RankPatternStar(saturated, 2.2), PatternRank::kStar);
  saturated.fwhm_px = 8.0;
  EXPECT_EQ(RankPatternStar(saturated, 2.2), PatternRank::kExcluded);
  for (uint32_t flag : {detect::kFlagHotPixel, detect::kFlagElongated}) {
    detect::Detection d = star;
    d.flags = flag;
    EXPECT_EQ(RankPatternStar(d, 2.2), PatternRank::kExcluded) << flag;
  }
  for (uint32_t flag : {detect::kFlagBlended, detect::kFlagEdge, detect::kFlagNotStar}) {
    detect::Detection d = star;
    d.flags = flag;
    EXPECT_EQ(RankPatternStar(d, 2.2), PatternRank::kDegraded) << flag;
  }
  detect::Detection faint = star;
  faint.snr = 7.0;
  EXPECT_EQ(RankPatternStar(faint, 2.2), PatternRank::kDegraded);
}

// 20 random pointings of a dense random sky on the 1024 x 768, 35 mm camera, 10 % false stars,
// 30 blobs brighter than every star: the star-ness ranking identifies every frame correctly;
// brightest-first (the same detections without SNR, FWHM and flags) fills all 24 pattern slots
// with blobs and identifies none (checked on the first 4 frames).
TEST(LisPatternStars, BrightBlobsDoNotTakeThePatternSlots) {
  const LisCamera camera = SmallCamera();
  const std::vector<catalog::CatalogStar> stars = RandomUniformSky(35000, 8.0, 7);
  PatternDatabaseOptions o = PatternDatabaseOptionsForCamera(camera.width_px, camera.height_px, camera.pixel_pitch_um,
                                                             camera.focal_length_mm, camera.focal_tolerance);
  o.max_magnitude = 7.0;
  const PatternDatabase db = BuildPatternDatabase(stars, o);
  std::mt19937 rng(1616);
  FrameNoise noise;
  noise.max_magnitude = 8.0;
  int identified = 0, wrong = 0, identified_brightest_first = 0, wrong_brightest_first = 0;
  const int frames = 20, brightest_first_frames = 4;
  double worst_arcsec = 0.0;
  for (int f = 0; f < frames; ++f) {
    const Eigen::Quaterniond truth = RandomAttitude(&rng);
    SimulatedFrame frame = SimulateFrame(stars, camera, truth, noise, o.epoch_jyear, &rng);
    GiveStarShapes(&frame.detections, &rng);
    AddBrightBlobs(30, camera.width_px, camera.height_px, &frame.detections, &rng);
    const LisResult r = IdentifyLostInSpace(frame.detections, camera, db);
    if (r.identified()) {
      ++identified;
      const double error_arcsec = AttitudeErrorRad(r.cam_from_icrs, truth) * kRadToArcsec;
      worst_arcsec = std::max(worst_arcsec, error_arcsec);
      wrong += error_arcsec > 360.0;
    } else {
      std::printf("frame %d: %s\n", f, r.reason.c_str());
    }
    if (f >= brightest_first_frames) continue;  // each failure searches every pattern: a few suffice
    const LisResult b = IdentifyLostInSpace(FluxOnly(frame.detections), camera, db);
    if (f == 0) std::printf("brightest first, frame 0: %s\n", b.reason.c_str());
    if (b.identified()) {
      ++identified_brightest_first;
      wrong_brightest_first += AttitudeErrorRad(b.cam_from_icrs, truth) * kRadToArcsec > 360.0;
    }
  }
  std::printf("star-ness ranking: %d/%d identified, %d wrong, worst attitude error %.1f\"; brightest first: %d/%d, %d wrong\n",
              identified, frames, wrong, worst_arcsec, identified_brightest_first, brightest_first_frames,
              wrong_brightest_first);
  EXPECT_EQ(identified, frames);
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(identified_brightest_first, 0);
  EXPECT_EQ(wrong_brightest_first, 0);
}

}  // namespace
}  // namespace starcal::identify::testing
