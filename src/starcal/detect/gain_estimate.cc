#include "starcal/detect/gain_estimate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "starcal/detect/internal/gaussian.h"
#include "starcal/detect/internal/pixel_profile.h"
#include "starcal/detect/internal/target_clones.h"

namespace starcal::detect {
namespace {

using Matrix5 = Eigen::Matrix<double, 5, 5>;

// One pixel of the regression, E[r^2] = alpha a + (beta + gamma F) b with beta = 1 / gain, a = noise^2 x
// (1 - 2 P_kk + (P diag(w^2) P^T)_kk) the background part (ADU^2) and b = m_k (1 - 2 P_kk) +
// sum_j P_kj^2 m_j the photon part (ADU), F the star's flux (ADU), all divided by a: E[y] = alpha +
// beta x + gamma z, z = F x, Var(y) = 2 E[y]^2. The gamma term is the error of a real PSF unlike the
// fitted Gaussian: it grows as F^2 from star to star where photon noise grows as F, which
// separates the two (within one star both follow its profile).
// Floats: a frame gives ~10^4 terms, and a fresh buffer of them costs more in page faults than
// the arithmetic.
struct PixelTerms {
  std::vector<float> x;  // b / a (1 / ADU)
  std::vector<float> z;  // F b / a, the model-error part (F the star's flux, ADU)
  std::vector<float> y;  // r^2 / a
  void clear() {
    x.clear();
    z.clear();
    y.clear();
  }
  void push_back(double bx, double cz, double ry) {
    x.push_back(static_cast<float>(bx));
    z.push_back(static_cast<float>(cz));
    y.push_back(static_cast<float>(ry));
  }
};

constexpr int kPairs = 15;  // the lower triangle of a symmetric 5 x 5 matrix, row by row

// A symmetric 5x5 matrix from its lower triangle.
Matrix5 FromLower(const double lower[kPairs]) {
  Matrix5 m;
  int p = 0;
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b <= a; ++b) m(a, b) = m(b, a) = lower[p++];
  return m;
}

// j^T K j = sum over the pairs of form[p] j_a j_b, K symmetric: its lower triangle with the
// off-diagonal doubled.
void QuadraticFormWeights(const Matrix5& k, double out[kPairs]) {
  int p = 0;
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b <= a; ++b) out[p++] = (a == b ? 1.0 : 2.0) * k(a, b);
}

// Per-pixel arrays of one star's window, each of n values (row-major), for the kernels below.
struct StarPixels {
  int n = 0;
  std::vector<double> jacobian[5];  // d model / d (x, y, flux, sigma, background), 0 where unusable
  std::vector<double> star;         // model star value m_k >= 0 (ADU)
  std::vector<double> residual;     // value - model (ADU)
  std::vector<double> products;     // kPairs x n: j_a j_b per pair
  std::vector<double> leverage, photon;
};

// G = sum_k j j^T and G_m = sum_k m_k j j^T (lower triangles), the products kept per pixel.
// Compiled for AVX-512, AVX2 and the baseline (picked at run time).
STARCAL_TARGET_CLONES("avx512f", "avx2", "default")
void NormalSums(StarPixels* s, double g[kPairs], double gm[kPairs]) {
  const int n = s->n;
  int p = 0;
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b <= a; ++b, ++p) {
      const double *ja = s->jacobian[a].data(), *jb = s->jacobian[b].data(), *m = s->star.data();
      double* out = s->products.data() + static_cast<size_t>(p) * n;
      double sum = 0, sum_m = 0;
#pragma omp simd reduction(+ : sum, sum_m)
      for (int k = 0; k < n; ++k) {
        out[k] = ja[k] * jb[k];
        sum += out[k];
        sum_m += m[k] * out[k];
      }
      g[p] = sum;
      gm[p] = sum_m;
    }
}

// Per pixel, leverage = sum_p form_p[p] products[p] and photon = sum_p form_m[p] products[p].
STARCAL_TARGET_CLONES("avx512f", "avx2", "default")
void QuadraticForms(StarPixels* s, const double form_p[kPairs], const double form_m[kPairs]) {
  const int n = s->n;
  double *leverage = s->leverage.data(), *photon = s->photon.data();
  std::fill_n(leverage, n, 0.0);
  std::fill_n(photon, n, 0.0);
  for (int p = 0; p < kPairs; ++p) {
    const double* pp = s->products.data() + static_cast<size_t>(p) * n;
    const double fp = form_p[p], fm = form_m[p];
#pragma omp simd
    for (int k = 0; k < n; ++k) {
      leverage[k] += fp * pp[k];
      photon[k] += fm * pp[k];
    }
  }
}

// The regression terms of the usable pixels of one star's window around its converged fit with
// background weights (constant w = 1 / noise^2). Residual r = (I - P) e for the fit linearised at
// its solution, P = J G^-1 J^T with G = J^T J, so E[r_k^2] = V_k (1 - 2 P_kk) + sum_j P_kj^2 V_j
// with V_j = alpha noise^2 + (beta + gamma F) m_j; P^2 = P gives sum_j P_kj^2 = P_kk and
// sum_j P_kj^2 m_j = j_k^T G^-1 (sum_j m_j j_j j_j^T) G^-1 j_k: two quadratic forms of j_k.
bool AddStarTerms(const StarWindow& w, const Centroid& fit, PixelTerms* terms) {
  Profile1D px, py;
  px.Compute(w.x0, w.width, fit.x_px, fit.psf_sigma_px);
  py.Compute(w.y0, w.height, fit.y_px, fit.psf_sigma_px);
  const double noise2 = w.noise_adu * w.noise_adu;
  const double flux = fit.flux_adu;
  const int n = w.width * w.height;
  thread_local StarPixels s;  // reused by the stars and frames a thread measures
  if (static_cast<int>(s.star.size()) < n) {
    for (std::vector<double>* v : {&s.jacobian[0], &s.jacobian[1], &s.jacobian[2], &s.jacobian[3], &s.jacobian[4],
                                   &s.star, &s.residual, &s.leverage, &s.photon})
      v->resize(n);
    s.products.resize(static_cast<size_t>(kPairs) * n);
  }
  s.n = n;
  int used = 0;
  for (int yi = 0; yi < w.height; ++yi)
    for (int xi = 0; xi < w.width; ++xi) {
      const int k = yi * w.width + xi;
      const double mask = w.usable[k] ? 1.0 : 0.0;
      const double gx = px.g[xi], gy = py.g[yi];
      s.jacobian[0][k] = mask * flux * px.dg_dc[xi] * gy;
      s.jacobian[1][k] = mask * flux * gx * py.dg_dc[yi];
      s.jacobian[2][k] = mask * gx * gy;
      s.jacobian[3][k] = mask * flux * (px.dg_ds[xi] * gy + gx * py.dg_ds[yi]);
      s.jacobian[4][k] = mask;
      s.star[k] = std::max(0.0, flux * gx * gy);
      s.residual[k] = w.value_adu[k] - (flux * gx * gy + fit.background_adu);
      used += w.usable[k] != 0;
    }
  if (used < 10) return false;
  double g[kPairs], gm[kPairs];
  NormalSums(&s, g, gm);
  const Matrix5 g_inverse = FromLower(g).inverse();
  if (!g_inverse.allFinite()) return false;
  double form_p[kPairs], form_m[kPairs];
  QuadraticFormWeights(g_inverse, form_p);
  QuadraticFormWeights(g_inverse * FromLower(gm) * g_inverse, form_m);
  QuadraticForms(&s, form_p, form_m);
  for (int k = 0; k < n; ++k) {
    if (!w.usable[k]) continue;
    const double a = noise2 * (1.0 - s.leverage[k]), keep = 1.0 - 2.0 * s.leverage[k];
    if (!(a > 0)) continue;
    const double x = (s.star[k] * keep + s.photon[k]) / a;
    terms->push_back(x, flux * x, s.residual[k] * s.residual[k] / a);
  }
  return true;
}

// Sums over the terms kept by the clip (y <= clip x mu) with weights 1 / mu^2,
// mu = theta . (1, x, z): the normal equations of the three coefficients.
struct RegressionSums {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  double wrr = 0;   // sum of w (y - mu)^2
  double kept = 0;  // terms kept
};

// Compiled for AVX-512, AVX2 and the baseline (picked at run time).
STARCAL_TARGET_CLONES("avx512f", "avx2", "default")
RegressionSums Sum(const PixelTerms& terms, const Eigen::Vector3d& theta, double clip) {
  double w = 0, wx = 0, wz = 0, wxx = 0, wxz = 0, wzz = 0, wy = 0, wxy = 0, wzy = 0, wrr = 0, kept = 0;
  const float *tx = terms.x.data(), *tz = terms.z.data(), *ty = terms.y.data();
  const double t0 = theta[0], t1 = theta[1], t2 = theta[2];
  const int n = static_cast<int>(terms.x.size());
#pragma omp simd reduction(+ : w, wx, wz, wxx, wxz, wzz, wy, wxy, wzy, wrr, kept)
  for (int k = 0; k < n; ++k) {
    const double x = tx[k], z = tz[k], y = ty[k];
    const double mu_raw = t0 + t1 * x + t2 * z;
    const double mu = mu_raw > 0.25 ? mu_raw : 0.25;
    const double in = y <= clip * mu ? 1.0 : 0.0;
    const double wt = in / (mu * mu);
    w += wt;
    wx += wt * x;
    wz += wt * z;
    wxx += wt * x * x;
    wxz += wt * x * z;
    wzz += wt * z * z;
    wy += wt * y;
    wxy += wt * x * y;
    wzy += wt * z * y;
    wrr += wt * (y - mu) * (y - mu);
    kept += in;
  }
  RegressionSums out;
  out.normal << w, wx, wz, wx, wxx, wxz, wz, wxz, wzz;
  out.rhs << wy, wxy, wzy;
  out.wrr = wrr;
  out.kept = kept;
  return out;
}

// Indices of the stars to use: usable, fit ok, SNR >= min_snr, no other star's centre within
// isolation_px, at most max_stars of the highest SNR.
std::vector<int> ChooseStars(const std::vector<StarWindow>& windows, const std::vector<Centroid>& fits,
                             const std::vector<char>& usable, const GainEstimateOptions& o) {
  const int count = static_cast<int>(fits.size());
  std::vector<double> x(count), y(count);
  for (int i = 0; i < count; ++i) {
    x[i] = fits[i].ok ? fits[i].x_px : windows[i].x0 + 0.5 * (windows[i].width - 1);
    y[i] = fits[i].ok ? fits[i].y_px : windows[i].y0 + 0.5 * (windows[i].height - 1);
  }
  std::vector<int> by_x(count);
  std::iota(by_x.begin(), by_x.end(), 0);
  std::sort(by_x.begin(), by_x.end(), [&](int a, int b) { return x[a] < x[b]; });
  std::vector<char> crowded(count, 0);
  for (int s = 0; s < count; ++s)
    for (int t = s + 1; t < count && x[by_x[t]] - x[by_x[s]] < o.isolation_px; ++t)
      if (std::hypot(x[by_x[t]] - x[by_x[s]], y[by_x[t]] - y[by_x[s]]) < o.isolation_px)
        crowded[by_x[s]] = crowded[by_x[t]] = 1;
  std::vector<int> chosen;
  for (int i = 0; i < count; ++i)
    if (usable[i] && !crowded[i] && fits[i].ok && fits[i].snr >= o.min_snr) chosen.push_back(i);
  std::sort(chosen.begin(), chosen.end(), [&](int a, int b) { return fits[a].snr > fits[b].snr; });
  if (static_cast<int>(chosen.size()) > o.max_stars) chosen.resize(o.max_stars);
  return chosen;
}

}  // namespace

GainEstimate EstimateGain(const std::vector<StarWindow>& windows, const std::vector<Centroid>& fits,
                          const std::vector<char>& usable, const GainEstimateOptions& options) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  GainEstimate out;
  out.gain_e_per_adu = out.sigma_e_per_adu = out.noise_scale = out.psf_model_error = kNaN;
  // Reused by the frames a thread detects (no fresh pages per frame).
  thread_local PixelTerms terms;
  terms.clear();
  for (int i : ChooseStars(windows, fits, usable, options))
    if (!(windows[i].gain_e_per_adu > 0)) out.stars += AddStarTerms(windows[i], fits[i], &terms);
  if (out.stars < options.min_stars) {
    out.reason = "too few stars: " + std::to_string(out.stars) + " isolated, unsaturated stars of SNR >= " +
                 std::to_string(static_cast<int>(options.min_snr)) + ", need " + std::to_string(options.min_stars);
    return out;
  }
  // Iteratively re-weighted least squares with weights 1 / (2 mu^2), the variance of a squared
  // Gaussian residual of mean mu, and pixels beyond clip_chi2 x mu left out. The model-error
  // coefficient gamma is kept >= 0 (fixed at 0 when it comes out negative, or when not fitted).
  Eigen::Vector3d theta(1.0, 0.0, 0.0);
  bool fit_model_error = options.fit_psf_model_error;
  RegressionSums sums;
  for (int iteration = 0; iteration < 30; ++iteration) {
    sums = Sum(terms, theta, options.clip_chi2);
    Eigen::Vector3d next = Eigen::Vector3d::Zero();
    if (fit_model_error) next = sums.normal.ldlt().solve(sums.rhs);
    if (!fit_model_error || next[2] < 0) {
      fit_model_error = false;
      next.head<2>() = sums.normal.topLeftCorner<2, 2>().ldlt().solve(sums.rhs.head<2>());
      next[2] = 0.0;
    }
    if (!next.allFinite()) break;
    const bool converged = ((next - theta).array().abs() <= 1e-6 * next.array().abs()).all();
    theta = next;
    if (converged) break;
  }
  sums = Sum(terms, theta, options.clip_chi2);
  // Fisher matrix of the coefficients fitted: the weights 1 / (2 mu^2) of squared Gaussian
  // residuals.
  const int fitted = fit_model_error ? 3 : 2;
  const Eigen::MatrixXd fisher = 0.5 * sums.normal.topLeftCorner(fitted, fitted);
  const double chi2 = 0.5 * sums.wrr;
  const int kept = static_cast<int>(sums.kept);
  const double alpha = theta[0], beta = theta[1];
  out.psf_model_error = theta[2];
  out.pixels = kept;
  out.noise_scale = alpha;
  const Eigen::MatrixXd covariance = fisher.inverse();
  // The squared residuals' spread can exceed a Gaussian's (star light a little unlike the model):
  // the 1-sigma is scaled by the reduced chi^2 when above 1.
  const double scale = kept > fitted ? std::sqrt(std::max(1.0, chi2 / (kept - fitted))) : kNaN;
  const double sigma_beta = std::sqrt(std::max(0.0, covariance(1, 1))) * scale;
  if (!(beta > 0) || !std::isfinite(sigma_beta)) {
    out.reason = "no photon noise measurable in the stars' residuals";
    return out;
  }
  out.gain_e_per_adu = 1.0 / beta;
  out.sigma_e_per_adu = sigma_beta / (beta * beta);
  if (!(out.sigma_e_per_adu <= options.max_relative_sigma * out.gain_e_per_adu)) {
    out.reason = "too few stars: the gain's 1-sigma is over " +
                 std::to_string(static_cast<int>(std::lround(100 * options.max_relative_sigma))) + " %";
    return out;
  }
  out.ok = true;
  return out;
}

BackgroundTransfer BackgroundPhotonTransfer(const std::vector<double>& level_adu, const std::vector<double>& noise_adu) {
  BackgroundTransfer out;
  const size_t n = level_adu.size();
  std::vector<char> kept(n, 1);
  double slope = 0, intercept = 0, sigma = 0;
  for (int round = 0; round < 3; ++round) {
    double s0 = 0, sl = 0, sv = 0;
    for (size_t i = 0; i < n; ++i)
      if (kept[i]) {
        s0 += 1;
        sl += level_adu[i];
        sv += noise_adu[i] * noise_adu[i];
      }
    if (s0 < 8) return out;
    const double mean_level = sl / s0, mean_variance = sv / s0;
    double sll = 0, slv = 0;
    for (size_t i = 0; i < n; ++i)
      if (kept[i]) {
        const double dl = level_adu[i] - mean_level;
        sll += dl * dl;
        slv += dl * (noise_adu[i] * noise_adu[i] - mean_variance);
      }
    if (!(sll > 0)) return out;
    slope = slv / sll;
    intercept = mean_variance - slope * mean_level;
    double srr = 0;
    for (size_t i = 0; i < n; ++i)
      if (kept[i]) srr += std::pow(noise_adu[i] * noise_adu[i] - (intercept + slope * level_adu[i]), 2);
    const double scatter = std::sqrt(srr / (s0 - 2));
    sigma = scatter / std::sqrt(sll);
    // Tiles off the line by more than 3 scatters (a bright star's halo, a gradient) are left out.
    for (size_t i = 0; i < n; ++i)
      kept[i] = std::fabs(noise_adu[i] * noise_adu[i] - (intercept + slope * level_adu[i])) <= 3.0 * scatter;
  }
  out.inverse_gain_per_adu = slope;
  out.sigma_per_adu = sigma;
  out.ok = std::isfinite(slope) && std::isfinite(sigma);
  return out;
}

bool PhotonLike(const GainEstimate& stars, const BackgroundTransfer& background, double tolerance_sigma) {
  if (!stars.ok || !background.ok) return true;
  const double from_stars = 1.0 / stars.gain_e_per_adu;
  const double sigma_stars = stars.sigma_e_per_adu / (stars.gain_e_per_adu * stars.gain_e_per_adu);
  // The background test has no power (its 1-sigma as large as the stars' photon term): no verdict.
  if (!(background.sigma_per_adu < 0.5 * from_stars)) return true;
  const double combined = std::hypot(sigma_stars, background.sigma_per_adu);
  return from_stars - background.inverse_gain_per_adu <= tolerance_sigma * combined ||
         from_stars <= 2.0 * background.inverse_gain_per_adu;
}

// A converged PSF fit's flux, SNR, FWHM and sigma_px into `d`, and its centre for kPsfFit.
void ApplyPsfFit(const Centroid& fit, CentroidMethod method, Detection* d) {
  d->flux = fit.flux_adu;
  d->snr = fit.snr;
  d->fwhm_px = kFwhmPerSigma * fit.psf_sigma_px;
  d->sigma_px = fit.sigma_px;
  if (method == CentroidMethod::kPsfFit) {
    d->x_px = fit.x_px;
    d->y_px = fit.y_px;
  }
}

// Without a gain: the gain estimated from the stars (`windows`, `fits` parallel to `detections`,
// fitted with background weights), and, when that worked, every star refitted with it and its
// detection updated (a star whose SNR then falls below min_snr is dropped).
void EstimateGainAndRefit(const DetectOptions& options, const BackgroundMap& background, int tile_px,
                          std::vector<StarWindow>* windows, std::vector<Centroid>* fits,
                          std::vector<Detection>* detections, DetectSummary* summary) {
  std::vector<char> usable(detections->size());
  for (size_t i = 0; i < usable.size(); ++i)
    usable[i] = ((*detections)[i].flags & (kFlagSaturated | kFlagEdge | kFlagBlended)) == 0;
  const GainEstimate estimate = EstimateGain(*windows, *fits, usable, GainEstimateOptions{});

  summary->gain_stars = estimate.stars;
  summary->gain_stars_e_per_adu = estimate.gain_e_per_adu;
  summary->gain_stars_sigma_e_per_adu = estimate.sigma_e_per_adu;
  summary->gain_noise_scale = estimate.noise_scale;
  summary->gain_psf_model_error = estimate.psf_model_error;
  // The background tiles' photon transfer, sampled at the tile centres, as a check.
  std::vector<double> levels, noises;
  for (int y = tile_px / 2; y < summary->height_px; y += tile_px)
    for (int x = tile_px / 2; x < summary->width_px; x += tile_px) {
      levels.push_back(background.LevelAt(x, y));
      noises.push_back(background.NoiseAt(x, y));
    }
  const BackgroundTransfer transfer = BackgroundPhotonTransfer(levels, noises);
  if (transfer.ok && transfer.inverse_gain_per_adu > 0) {
    summary->gain_background_e_per_adu = 1.0 / transfer.inverse_gain_per_adu;
    summary->gain_background_sigma_e_per_adu =
        transfer.sigma_per_adu / (transfer.inverse_gain_per_adu * transfer.inverse_gain_per_adu);
  }
  if (!estimate.ok) {
    summary->gain_source = GainSource::kTooFewStars;
    summary->gain_reason = estimate.reason;
    return;
  }
  if (!PhotonLike(estimate, transfer, 5.0)) {
    summary->gain_source = GainSource::kNotPhotonLike;
    summary->gain_reason = "the stars' residuals give " + std::to_string(estimate.gain_e_per_adu) +
                           " e/ADU, the background tiles' photon transfer 1 / " +
                           std::to_string(transfer.inverse_gain_per_adu) + " e/ADU";
    return;
  }
  summary->gain_source = GainSource::kEstimated;
  summary->gain_e_per_adu = estimate.gain_e_per_adu;
  summary->gain_sigma_e_per_adu = estimate.sigma_e_per_adu;
  RefitWithGain(estimate.gain_e_per_adu, windows, fits);
  std::vector<Detection> kept;
  kept.reserve(detections->size());
  for (size_t i = 0; i < detections->size(); ++i) {
    Detection d = (*detections)[i];
    if ((*fits)[i].ok) ApplyPsfFit((*fits)[i], options.centroid, &d);
    if (!(d.snr >= options.min_snr)) {
      ++summary->low_snr;
      continue;
    }
    kept.push_back(d);
  }
  detections->swap(kept);
}

void RefitWithGain(double gain_e_per_adu, std::vector<StarWindow>* windows, std::vector<Centroid>* fits) {
  for (size_t i = 0; i < fits->size(); ++i) {
    Centroid& fit = (*fits)[i];
    StarWindow& window = (*windows)[i];
    window.gain_e_per_adu = gain_e_per_adu;
    if (!fit.ok) continue;
    const Centroid refit = PsfFitCentroid(window, fit.x_px, fit.y_px, fit.psf_sigma_px, fit.flux_adu, true);
    if (refit.ok) fit = refit;
  }
}

}  // namespace starcal::detect
