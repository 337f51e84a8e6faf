#include "starcal/detect/clipped_noise.h"

#include "starcal/detect/background.h"
#include "starcal/detect/internal/gaussian.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace starcal::detect {
namespace {


double Density(double z) { return std::isfinite(z) ? kInvSqrt2Pi * std::exp(-0.5 * z * z) : 0.0; }
// Upper tail Q(z) = P(Z > z), accurate far out in both tails.
double Upper(double z) { return 0.5 * std::erfc(z * kInvSqrt2); }

// Probability of the interval (zlo, zhi] of a unit normal (zlo may be -inf, zhi +inf), and its
// derivatives with respect to mu and t = log sigma (z = (value - mu) / sigma).
struct Interval {
  double p = 0, dp_dmu = 0, dp_dt = 0;
};

Interval IntervalProbability(double zlo, double zhi, double sigma) {
  Interval r;
  r.p = zlo > 0 ? Upper(zlo) - Upper(zhi) : Upper(-zhi) - Upper(-zlo);
  r.p = std::max(r.p, 1e-300);
  const double flo = Density(zlo), fhi = Density(zhi);
  r.dp_dmu = -(fhi - flo) / sigma;
  r.dp_dt = -((std::isfinite(zhi) ? zhi * fhi : 0.0) - (std::isfinite(zlo) ? zlo * flo : 0.0));
  return r;
}

// Log-likelihood of the samples in bins [0, upper_bin] under (mu, sigma), conditional on
// q <= value of upper_bin when `truncate`; optionally its score and Fisher information.
double LogLikelihood(const unsigned* counts, int first_value, int upper_bin, bool censored, bool truncate, double mu,
                     double sigma, Eigen::Vector2d* score, Eigen::Matrix2d* fisher) {
  Interval total;
  total.p = 1.0;
  if (truncate) total = IntervalProbability(-INFINITY, (first_value + upper_bin + 0.5 - mu) / sigma, sigma);
  const Eigen::Vector2d total_log_gradient(total.dp_dmu / total.p, total.dp_dt / total.p);
  double log_likelihood = 0, kept = 0;
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  for (int b = 0; b <= upper_bin; ++b) {
    const double value = first_value + b;
    const double zlo = (b == 0 && censored) ? -INFINITY : (value - 0.5 - mu) / sigma;
    const Interval k = IntervalProbability(zlo, (value + 0.5 - mu) / sigma, sigma);
    const Eigen::Vector2d log_gradient = Eigen::Vector2d(k.dp_dmu / k.p, k.dp_dt / k.p) - total_log_gradient;
    const double r = k.p / total.p;  // conditional probability of the bin
    log_likelihood += counts[b] * std::log(r);
    kept += counts[b];
    g += counts[b] * log_gradient;
    info += r * log_gradient * log_gradient.transpose();
  }
  if (score != nullptr) *score = g;
  if (fisher != nullptr) *fisher = kept * info;
  return log_likelihood;
}

// Fisher scoring in (mu, log sigma) from the starting values; false if it does not converge.
bool Maximise(const unsigned* counts, int first_value, int upper_bin, bool censored, bool truncate, double* mu,
              double* sigma) {
  double t = std::log(*sigma);
  Eigen::Vector2d score;
  Eigen::Matrix2d fisher;
  double current = LogLikelihood(counts, first_value, upper_bin, censored, truncate, *mu, *sigma, &score, &fisher);
  for (int iteration = 0; iteration < 60; ++iteration) {
    if (!(fisher.determinant() > 0)) return false;
    Eigen::Vector2d step = fisher.ldlt().solve(score);
    const double s = std::exp(t);
    step[0] = std::clamp(step[0], -3.0 * s, 3.0 * s);
    step[1] = std::clamp(step[1], -1.0, 1.0);
    bool accepted = false;
    for (int halving = 0; halving < 20; ++halving) {
      const double trial_mu = *mu + step[0], trial_t = t + step[1];
      const double trial = LogLikelihood(counts, first_value, upper_bin, censored, truncate, trial_mu,
                                         std::exp(trial_t), nullptr, nullptr);
      if (trial >= current - 1e-12 * std::fabs(current)) {
        *mu = trial_mu;
        t = trial_t;
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) break;  // at the maximum to rounding
    current = LogLikelihood(counts, first_value, upper_bin, censored, truncate, *mu, std::exp(t), &score, &fisher);
    if (std::fabs(step[0]) < 1e-5 * std::exp(t) && std::fabs(step[1]) < 1e-5) break;
  }
  *sigma = std::exp(t);
  return std::isfinite(*mu) && std::isfinite(*sigma) && *sigma > 0;
}

}  // namespace

bool FitClippedGaussian(const unsigned* counts, int first_value, int bins, double clip_sigma,
                        ClippedGaussianFit* fit) {
  double n = 0;
  int last_bin = -1, distinct = 0;
  for (int b = 0; b < bins; ++b) {
    n += counts[b];
    if (counts[b] > 0) { last_bin = b; ++distinct; }
  }
  if (n < 16 || distinct < 2) return false;
  const bool censored = first_value == 0;
  // First upper cut: the 90 % quantile (star pixels are a few per cent of a tile's samples),
  // at least two bins above the first so that a truncated fit keeps two free ratios.
  int upper_bin = 0;
  for (double below = 0; upper_bin < last_bin; ++upper_bin) {
    below += counts[upper_bin];
    if (below >= 0.9 * n) break;
  }
  upper_bin = std::min(last_bin, std::max(upper_bin, 2));
  // Start: mean and std of the kept samples.
  double kept = 0, sum = 0, sum2 = 0;
  for (int b = 0; b <= upper_bin; ++b) {
    kept += counts[b];
    sum += counts[b] * double(b);
    sum2 += counts[b] * double(b) * b;
  }
  double mu = first_value + sum / kept;
  double sigma = std::max(0.3, std::sqrt(std::max(0.0, sum2 / kept - (sum / kept) * (sum / kept))));
  for (int round = 0; round < 8; ++round) {
    const bool truncate = upper_bin < last_bin;
    if (!Maximise(counts, first_value, upper_bin, censored, truncate, &mu, &sigma)) return false;
    const int next = std::min(last_bin, std::max(2, static_cast<int>(std::floor(mu + clip_sigma * sigma + 0.5)) - first_value));
    if (next == upper_bin) break;
    upper_bin = next;
  }
  fit->mu_adu = mu;
  fit->sigma_adu = sigma;
  fit->noise_adu = std::sqrt(sigma * sigma + 1.0 / 12.0);
  fit->censored = censored;
  if (censored) {
    // E[q] = sum over k >= 1 of P(q >= k) = sum of Q((k - 1/2 - mu) / sigma).
    double mean = 0;
    for (int k = 1; k < 1 << 20; ++k) {
      const double term = Upper((k - 0.5 - mu) / sigma);
      mean += term;
      if (k > mu && term < 1e-12) break;
    }
    fit->mean_adu = mean;
    fit->clipped_fraction = 1.0 - Upper((0.5 - mu) / sigma);
  } else {
    fit->mean_adu = mu;
    fit->clipped_fraction = 0.0;
  }
  return true;
}

}  // namespace starcal::detect

// ---- BackgroundMap's use of the model (members declared in background.h) -------------------

namespace starcal::detect {

void BackgroundMap::ApplyClippedFit(const ClippedGaussianFit& fit, int tile) {
  level_[tile] = static_cast<float>(fit.mean_adu);
  noise_[tile] = static_cast<float>(fit.noise_adu);
  latent_level_[tile] = static_cast<float>(fit.mu_adu);
  latent_sigma_[tile] = static_cast<float>(fit.sigma_adu);
  clipped_[tile] = static_cast<float>(fit.clipped_fraction);
  model_tile_[tile] = 1;
}

void BackgroundMap::SummariseNoiseModel(const std::vector<char>& valid) {
  std::vector<float> level, sigma, clipped;
  int model_tiles = 0;
  for (size_t k = 0; k < valid.size(); ++k) {
    if (!valid[k]) continue;
    level.push_back(latent_level_[k]);
    sigma.push_back(latent_sigma_[k]);
    clipped.push_back(clipped_[k]);
    model_tiles += model_tile_[k];
  }
  if (level.empty()) return;
  auto median = [](std::vector<float>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return static_cast<double>(v[v.size() / 2]);
  };
  clipped_model_tile_fraction_ = static_cast<double>(model_tiles) / level.size();
  median_latent_level_ = median(level);
  median_latent_sigma_ = median(sigma);
  median_clipped_fraction_ = median(clipped);
}

}  // namespace starcal::detect
