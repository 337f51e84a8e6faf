// The noise model without a GAIN keyword (issue 17): the gain estimated from the stars' PSF-fit
// residuals (detect/gain_estimate.h) against the rendered truth, and the centroids of isolated
// SNR >= 50 stars refitted with it against each star's Cramer-Rao bound, per SNR band, on
// OG-VT-like frames rendered at gains 0.5, 1 and 4 e/ADU with the GAIN keyword removed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "starcal/detect/detect.h"
#include "starcal/detect/gain_estimate.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

using testing::CramerRao;
using testing::Nearest;

constexpr int kBands = 3;
constexpr double kBandEdges[kBands + 1] = {50, 100, 200, 400};

struct BandErrors {
  double sum_ratio2[kBands] = {0, 0, 0};   // sum of (error / CRB)^2 over axes
  double sum_sigma_ratio[kBands] = {0, 0, 0};  // sum of reported sigma_px / CRB over stars
  int axes[kBands] = {0, 0, 0};
  int missed = 0;
  double rms(int band) const { return std::sqrt(sum_ratio2[band] / axes[band]); }
  double sigma_ratio(int band) const { return sum_sigma_ratio[band] / (axes[band] / 2); }
};

int Band(double snr) {
  for (int b = 0; b < kBands; ++b)
    if (snr >= kBandEdges[b] && snr < kBandEdges[b + 1]) return b;
  return -1;
}

// Isolated stars (20 px grid) of bound SNR 50 .. 400 on a 640 x 640 frame, GAIN keyword removed.
struct GainFrame {
  image::RenderOptions camera;
  std::vector<image::RenderStar> stars;
  image::Image image;
};

GainFrame RenderWithoutGain(double gain_e_per_adu, uint64_t seed) {
  GainFrame f;
  f.camera = testing::NoisyCamera(640, 640, 2.0, seed);
  f.camera.gain_e_per_adu = gain_e_per_adu;
  f.stars = testing::GridStars(f.camera, 20.0, 0.0, static_cast<unsigned>(seed) + 7);
  for (size_t i = 0; i < f.stars.size(); ++i) {
    const double snr = 50.0 * std::pow(8.0, (i % 16) / 15.0) * (i % 16 == 15 ? 0.999 : 1.0);  // 50 .. < 400
    f.stars[i].flux_e = testing::FluxForSnr(snr, f.stars[i].x_px, f.stars[i].y_px, f.camera);
  }
  f.image = image::RenderStarImage(f.stars, f.camera);
  f.image.metadata().erase("GAIN");
  return f;
}

void Accumulate(const GainFrame& f, const std::vector<Detection>& found, BandErrors* e) {
  for (const auto& star : f.stars) {
    const testing::StarBound bound = CramerRao(star, f.camera);
    const int band = Band(bound.snr);
    if (band < 0) continue;
    const int k = Nearest(found, star.x_px, star.y_px, 1.0);
    if (k < 0) {
      ++e->missed;
      continue;
    }
    const double ex = found[k].x_px - star.x_px, ey = found[k].y_px - star.y_px;
    e->sum_ratio2[band] += ex * ex / (bound.sigma_x_px * bound.sigma_x_px) + ey * ey / (bound.sigma_y_px * bound.sigma_y_px);
    e->axes[band] += 2;
    e->sum_sigma_ratio[band] += found[k].sigma_px / (0.5 * (bound.sigma_x_px + bound.sigma_y_px));
  }
}

DetectOptions NoGainOptions(bool estimate_gain) {
  DetectOptions o;
  o.fwhm_guess_px = 2.0;
  o.estimate_gain = estimate_gain;
  return o;
}

class NoGainKeyword : public ::testing::TestWithParam<double> {};

TEST_P(NoGainKeyword, GainEstimatedAndCentroidsAtTheBoundPerSnrBand) {
  const double gain = GetParam();
  BandErrors estimated, background_only, keyword;
  double sum_pull2 = 0;
  const int frames = 3;
  for (int f = 0; f < frames; ++f) {
    const GainFrame frame = RenderWithoutGain(gain, 500 + 10 * static_cast<uint64_t>(gain * 4) + f);
    DetectSummary summary;
    Accumulate(frame, DetectStars(frame.image, NoGainOptions(true), &summary), &estimated);
    Accumulate(frame, DetectStars(frame.image, NoGainOptions(false), nullptr), &background_only);
    DetectOptions with_gain = NoGainOptions(false);
    with_gain.gain_e_per_adu = gain;
    Accumulate(frame, DetectStars(frame.image, with_gain, nullptr), &keyword);
    const double error = summary.gain_e_per_adu / gain - 1.0;
    sum_pull2 += std::pow((summary.gain_e_per_adu - gain) / summary.gain_sigma_e_per_adu, 2);
    std::printf("gain %.2f frame %d: estimated %.4f +- %.4f e/ADU (%+.2f %%, %d stars, PSF model error %.2e), source %s\n",
                gain, f, summary.gain_e_per_adu, summary.gain_sigma_e_per_adu, 100 * error, summary.gain_stars,
                summary.gain_psf_model_error,
                GainSourceName(summary.gain_source));
    EXPECT_EQ(summary.gain_source, GainSource::kEstimated);
    EXPECT_LE(std::fabs(error), 0.05);
  }
  const double pull_rms = std::sqrt(sum_pull2 / frames);
  std::printf("gain %.2f: RMS of (estimate - truth) / sigma over %d frames %.2f\n", gain, frames, pull_rms);
  EXPECT_LE(pull_rms, 3.0);  // the reported 1-sigma is not wildly optimistic
  for (int b = 0; b < kBands; ++b) {
    std::printf("gain %.2f SNR %3.0f-%3.0f: error/CRB RMS estimated gain %.3f (sigma_px/CRB %.3f, %d axes), "
                "background weights %.3f (sigma_px/CRB %.3f), gain given %.3f\n",
                gain, kBandEdges[b], kBandEdges[b + 1], estimated.rms(b), estimated.sigma_ratio(b), estimated.axes[b],
                background_only.rms(b), background_only.sigma_ratio(b), keyword.rms(b));
    EXPECT_LE(estimated.rms(b), 1.05);
    EXPECT_GE(estimated.rms(b), 0.93);  // below the bound would mean the bound (or the test) is wrong
    EXPECT_NEAR(estimated.sigma_ratio(b), 1.0, 0.05);  // sigma_px includes the photon noise
    EXPECT_GE(estimated.axes[b], 1000);
  }
  EXPECT_EQ(estimated.missed, 0);
}

INSTANTIATE_TEST_SUITE_P(Gains, NoGainKeyword, ::testing::Values(0.5, 1.0, 4.0));

TEST(GainSource, KeywordOptionAndTooFewStars) {
  GainFrame frame = RenderWithoutGain(1.0, 700);
  DetectSummary summary;
  frame.image.metadata()["GAIN"] = "2.5";
  DetectStars(frame.image, NoGainOptions(true), &summary);
  EXPECT_EQ(summary.gain_source, GainSource::kKeyword);
  EXPECT_EQ(summary.gain_e_per_adu, 2.5);
  EXPECT_EQ(summary.gain_sigma_e_per_adu, 0.0);
  DetectOptions given = NoGainOptions(true);
  given.gain_e_per_adu = 3.0;
  DetectStars(frame.image, given, &summary);
  EXPECT_EQ(summary.gain_source, GainSource::kOption);
  EXPECT_EQ(summary.gain_e_per_adu, 3.0);

  // Four stars: too few to estimate; the fit falls back to background weights, unchanged.
  const image::RenderOptions camera = testing::NoisyCamera(200, 200, 2.0, 701);
  std::vector<image::RenderStar> stars = {{50.3, 50.2, 20000}, {150.1, 50.4, 20000}, {50.2, 149.7, 20000}, {149.6, 150.3, 20000}};
  image::Image few = image::RenderStarImage(stars, camera);
  few.metadata().erase("GAIN");
  const std::vector<Detection> tried = DetectStars(few, NoGainOptions(true), &summary);
  EXPECT_EQ(summary.gain_source, GainSource::kTooFewStars);
  EXPECT_STREQ(GainSourceName(summary.gain_source), "none (too few stars)");
  EXPECT_TRUE(std::isnan(summary.gain_e_per_adu));
  EXPECT_FALSE(summary.gain_reason.empty());
  const std::vector<Detection> off = DetectStars(few, NoGainOptions(false), &summary);
  EXPECT_EQ(summary.gain_source, GainSource::kNotEstimated);
  ASSERT_EQ(tried.size(), 4u);
  ASSERT_EQ(off.size(), tried.size());
  for (size_t i = 0; i < off.size(); ++i) {
    EXPECT_EQ(off[i].x_px, tried[i].x_px);
    EXPECT_EQ(off[i].sigma_px, tried[i].sigma_px);
  }
}

// Background tiles on a vignetted sky: noise^2 = 64 + level / 0.5 (bias 100 ADU, gain 0.5
// e/ADU), levels 150 .. 450 ADU with 2 % scatter on the variance and two tiles pulled by star
// halos; the slope must come back, and the photon-like verdict must follow it.
TEST(GainSource, BackgroundPhotonTransferAndThePhotonLikeCheck) {
  std::vector<double> levels, noises;
  for (int i = 0; i < 60; ++i) {
    const double level = 150.0 + 5.0 * i;
    const double variance = (64.0 + (level - 100.0) / 0.5) * (1.0 + 0.02 * std::sin(1.7 * i));
    levels.push_back(level);
    noises.push_back(std::sqrt(variance * (i == 7 || i == 31 ? 3.0 : 1.0)));
  }
  const BackgroundTransfer transfer = BackgroundPhotonTransfer(levels, noises);
  ASSERT_TRUE(transfer.ok);
  EXPECT_NEAR(transfer.inverse_gain_per_adu, 2.0, 0.05);
  EXPECT_LT(transfer.sigma_per_adu, 0.05);
  GainEstimate stars;
  stars.ok = true;
  stars.gain_e_per_adu = 0.51;
  stars.sigma_e_per_adu = 0.01;
  EXPECT_TRUE(PhotonLike(stars, transfer, 5.0));
  stars.gain_e_per_adu = 0.01;  // 100 / e/ADU: the stars' residuals far above photon noise
  stars.sigma_e_per_adu = 0.001;
  EXPECT_FALSE(PhotonLike(stars, transfer, 5.0));
  // A flat sky: no level range, no verdict.
  const BackgroundTransfer flat = BackgroundPhotonTransfer(std::vector<double>(60, 150.0), noises);
  EXPECT_FALSE(flat.ok);
  EXPECT_TRUE(PhotonLike(stars, flat, 5.0));
}

}  // namespace
}  // namespace starcal::detect
