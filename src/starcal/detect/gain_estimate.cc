#include "starcal/detect/gain_estimate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "starcal/detect/internal/pixel_profile.h"

namespace starcal::detect {
namespace {

using Vector5 = Eigen::Matrix<double, 5, 1>;
using Matrix5 = Eigen::Matrix<double, 5, 5>;

// One pixel of the regression: E[y] = alpha a + beta b, beta = 1 / gain.
struct PixelTerm {
  double a;  // noise^2 x (1 - 2 P_kk + (P diag(w^2) P^T)_kk): the background part (ADU^2)
  double b;  // m_k (1 - 2 P_kk) + sum_j P_kj^2 m_j: the photon part (ADU, times 1 / gain)
  double y;  // squared residual of the fit (ADU^2)
};

// The regression terms of the usable pixels of one star's window around its converged fit.
// Residual r = (I - P) e for the fit linearised at its solution, P = J C J^T W, C = (J^T W J)^-1,
// so E[r_k^2] = V_k (1 - 2 P_kk) + sum_j P_kj^2 V_j with V_j = alpha noise^2 + beta m_j, and
// sum_j P_kj^2 V_j = u^T (sum_j w_j^2 V_j j_j j_j^T) u with u = C j_k.
bool AddStarTerms(const StarWindow& w, const Centroid& fit, std::vector<PixelTerm>* terms) {
  Profile1D px, py;
  px.Compute(w.x0, w.width, fit.x_px, fit.psf_sigma_px);
  py.Compute(w.y0, w.height, fit.y_px, fit.psf_sigma_px);
  const double noise2 = w.noise_adu * w.noise_adu;
  const double inv_gain = w.gain_e_per_adu > 0 ? 1.0 / w.gain_e_per_adu : 0.0;
  const double flux = fit.flux_adu;
  const int n = w.width * w.height;
  std::vector<Vector5> jacobian(n);
  std::vector<double> star(n), weight(n), residual(n);
  Matrix5 h = Matrix5::Zero(), m0 = Matrix5::Zero(), m1 = Matrix5::Zero();
  int used = 0;
  for (int yi = 0; yi < w.height; ++yi)
    for (int xi = 0; xi < w.width; ++xi) {
      const int k = yi * w.width + xi;
      if (!w.usable[k]) continue;
      const double gx = px.g[xi], gy = py.g[yi];
      Vector5& j = jacobian[k];
      j << flux * px.dg_dc[xi] * gy, flux * gx * py.dg_dc[yi], gx * gy,
          flux * (px.dg_ds[xi] * gy + gx * py.dg_ds[yi]), 1.0;
      star[k] = std::max(0.0, flux * gx * gy);
      weight[k] = 1.0 / (noise2 + star[k] * inv_gain);
      residual[k] = w.value_adu[k] - (flux * gx * gy + fit.background_adu);
      const Matrix5 jj = j * j.transpose();
      h += weight[k] * jj;
      m0 += weight[k] * weight[k] * jj;
      m1 += weight[k] * weight[k] * star[k] * jj;
      ++used;
    }
  if (used < 10) return false;
  const Matrix5 c = h.inverse();
  if (!c.allFinite()) return false;
  for (int k = 0; k < n; ++k) {
    if (!w.usable[k]) continue;
    const Vector5 u = c * jacobian[k];
    const double leverage = weight[k] * jacobian[k].dot(u);
    const double q0 = u.dot(m0 * u), q1 = u.dot(m1 * u);
    terms->push_back({noise2 * (1.0 - 2.0 * leverage + q0), star[k] * (1.0 - 2.0 * leverage) + q1,
                      residual[k] * residual[k]});
  }
  return true;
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
  out.gain_e_per_adu = out.sigma_e_per_adu = out.noise_scale = kNaN;
  std::vector<PixelTerm> terms;
  for (int i : ChooseStars(windows, fits, usable, options)) out.stars += AddStarTerms(windows[i], fits[i], &terms);
  if (out.stars < options.min_stars) {
    out.reason = "too few stars: " + std::to_string(out.stars) + " isolated, unsaturated stars of SNR >= " +
                 std::to_string(static_cast<int>(options.min_snr)) + ", need " + std::to_string(options.min_stars);
    return out;
  }
  // Iteratively re-weighted least squares with weights 1 / (2 mu^2), the variance of a squared
  // Gaussian residual of mean mu, and pixels beyond clip_chi2 x mu left out.
  double alpha = 1.0, beta = 0.0;
  Eigen::Matrix2d fisher = Eigen::Matrix2d::Zero();
  double chi2 = 0;
  int kept = 0;
  for (int iteration = 0; iteration < 12; ++iteration) {
    Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (const PixelTerm& t : terms) {
      const double mu = std::max(alpha * t.a + beta * t.b, 0.25 * t.a);
      if (!(mu > 0) || t.y > options.clip_chi2 * mu) continue;
      const double wt = 1.0 / (mu * mu);
      normal(0, 0) += wt * t.a * t.a;
      normal(0, 1) += wt * t.a * t.b;
      normal(1, 1) += wt * t.b * t.b;
      rhs[0] += wt * t.a * t.y;
      rhs[1] += wt * t.b * t.y;
    }
    normal(1, 0) = normal(0, 1);
    const Eigen::Vector2d next = normal.ldlt().solve(rhs);
    if (!next.allFinite()) break;
    const bool converged = std::fabs(next[0] - alpha) < 1e-7 * std::fabs(alpha) &&
                           std::fabs(next[1] - beta) < 1e-7 * (std::fabs(beta) + 1e-12);
    alpha = next[0];
    beta = next[1];
    if (converged) break;
  }
  for (const PixelTerm& t : terms) {
    const double mu = std::max(alpha * t.a + beta * t.b, 0.25 * t.a);
    if (!(mu > 0) || t.y > options.clip_chi2 * mu) continue;
    const double wt = 0.5 / (mu * mu);
    fisher(0, 0) += wt * t.a * t.a;
    fisher(0, 1) += wt * t.a * t.b;
    fisher(1, 1) += wt * t.b * t.b;
    chi2 += wt * (t.y - mu) * (t.y - mu);
    ++kept;
  }
  fisher(1, 0) = fisher(0, 1);
  out.pixels = kept;
  out.noise_scale = alpha;
  const Eigen::Matrix2d covariance = fisher.inverse();
  // The squared residuals' spread can exceed a Gaussian's (star light a little unlike the model):
  // the 1-sigma is scaled by the reduced chi^2 when above 1.
  const double scale = kept > 2 ? std::sqrt(std::max(1.0, chi2 / (kept - 2))) : kNaN;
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

void RefitWithGain(double gain_e_per_adu, std::vector<StarWindow>* windows, std::vector<Centroid>* fits) {
  for (size_t i = 0; i < fits->size(); ++i) {
    Centroid& fit = (*fits)[i];
    StarWindow& window = (*windows)[i];
    window.gain_e_per_adu = gain_e_per_adu;
    if (!fit.ok) continue;
    const Centroid refit = PsfFitCentroid(window, fit.x_px, fit.y_px, fit.psf_sigma_px, fit.flux_adu);
    if (refit.ok) fit = refit;
  }
}

}  // namespace starcal::detect
