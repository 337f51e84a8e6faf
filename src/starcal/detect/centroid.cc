#include "starcal/detect/centroid.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace starcal::detect {
namespace {

constexpr double kInvSqrt2 = 0.70710678118654752;
constexpr double kInvSqrt2Pi = 0.39894228040143268;

// 1-D pixel-integrated Gaussian profile of the window's pixels and its derivatives with
// respect to the centre c and the width s: g[i] = integral over pixel i.
struct Profile1D {
  std::vector<double> g, dg_dc, dg_ds;
  void Compute(int first_pixel, int count, double c, double s) {
    g.resize(count);
    dg_dc.resize(count);
    dg_ds.resize(count);
    const double inv_s = 1.0 / s;
    double u = first_pixel - 0.5 - c;  // lower edge of the first pixel, relative to the centre
    double erf_lo = std::erf(u * inv_s * kInvSqrt2);
    double den_lo = kInvSqrt2Pi * inv_s * std::exp(-0.5 * u * u * inv_s * inv_s);
    for (int i = 0; i < count; ++i) {
      const double u_hi = u + 1.0;
      const double erf_hi = std::erf(u_hi * inv_s * kInvSqrt2);
      const double den_hi = kInvSqrt2Pi * inv_s * std::exp(-0.5 * u_hi * u_hi * inv_s * inv_s);
      g[i] = 0.5 * (erf_hi - erf_lo);
      dg_dc[i] = -(den_hi - den_lo);
      dg_ds[i] = -(u_hi * den_hi - u * den_lo) * inv_s;
      u = u_hi;
      erf_lo = erf_hi;
      den_lo = den_hi;
    }
  }
};

struct FitState {
  Eigen::Matrix<double, 5, 5> hessian;  // J^T W J (Fisher matrix of the parameters)
  Eigen::Matrix<double, 5, 1> gradient; // J^T W r
  double chi2 = 0.0;      // with the given weights
  double chi2_own = 0.0;  // with the weights of this model itself
  int used = 0;
};

// Parameters p = (x, y, flux, sigma, background). The normal equations use the per-pixel
// weights `weights_in` (from the previous accepted model; null: this model's own), and the
// weights of this model, 1 / (noise^2 + star / gain), are written to `weights_out`. Keeping
// the weights fixed within a step makes chi^2 comparable between the current and the trial
// parameters (iteratively re-weighted least squares).
FitState Evaluate(const StarWindow& w, const Eigen::Matrix<double, 5, 1>& p, const std::vector<double>* weights_in,
                  std::vector<double>* weights_out, Profile1D* px, Profile1D* py) {
  px->Compute(w.x0, w.width, p[0], p[3]);
  py->Compute(w.y0, w.height, p[1], p[3]);
  FitState s;
  s.hessian.setZero();
  s.gradient.setZero();
  const double noise2 = w.noise_adu * w.noise_adu;
  const double inv_gain = w.gain_e_per_adu > 0 ? 1.0 / w.gain_e_per_adu : 0.0;
  const double flux = p[2], background = p[4];
  // Sums of the normal equations in scalars (lower triangle of J^T W J, and J^T W r).
  double h00 = 0, h10 = 0, h11 = 0, h20 = 0, h21 = 0, h22 = 0, h30 = 0, h31 = 0, h32 = 0, h33 = 0;
  double h40 = 0, h41 = 0, h42 = 0, h43 = 0, h44 = 0, g0 = 0, g1 = 0, g2 = 0, g3 = 0, g4 = 0, chi2 = 0, chi2_own = 0;
  weights_out->resize(w.value_adu.size());
  for (int yi = 0; yi < w.height; ++yi) {
    const double gy = py->g[yi], dgy = py->dg_dc[yi], sgy = py->dg_ds[yi];
    const double* values = &w.value_adu[yi * w.width];
    const char* usable = &w.usable[yi * w.width];
    for (int xi = 0; xi < w.width; ++xi) {
      if (!usable[xi]) continue;
      const double gx = px->g[xi];
      const double shape = gx * gy;
      const double star = flux * shape;
      const double own_weight = 1.0 / (noise2 + std::max(star, 0.0) * inv_gain);
      const int k = yi * w.width + xi;
      const double weight = weights_in != nullptr ? (*weights_in)[k] : own_weight;
      (*weights_out)[k] = own_weight;
      const double residual = values[xi] - (star + background);
      chi2_own += own_weight * residual * residual;
      const double j0 = flux * px->dg_dc[xi] * gy, j1 = flux * gx * dgy, j2 = shape;
      const double j3 = flux * (px->dg_ds[xi] * gy + gx * sgy);
      const double w0 = weight * j0, w1 = weight * j1, w2 = weight * j2, w3 = weight * j3;
      h00 += w0 * j0; h10 += w1 * j0; h11 += w1 * j1; h20 += w2 * j0; h21 += w2 * j1; h22 += w2 * j2;
      h30 += w3 * j0; h31 += w3 * j1; h32 += w3 * j2; h33 += w3 * j3;
      h40 += w0; h41 += w1; h42 += w2; h43 += w3; h44 += weight;
      g0 += w0 * residual; g1 += w1 * residual; g2 += w2 * residual; g3 += w3 * residual; g4 += weight * residual;
      chi2 += weight * residual * residual;
      ++s.used;
    }
  }
  s.hessian << h00, h10, h20, h30, h40,  //
      h10, h11, h21, h31, h41,           //
      h20, h21, h22, h32, h42,           //
      h30, h31, h32, h33, h43,           //
      h40, h41, h42, h43, h44;
  s.gradient << g0, g1, g2, g3, g4;
  s.chi2 = chi2;
  s.chi2_own = chi2_own;
  return s;
}

}  // namespace

Centroid FirstMomentCentroid(const StarWindow& w, double threshold_adu) {
  double sum = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int n = 0;
  for (int yi = 0; yi < w.height; ++yi)
    for (int xi = 0; xi < w.width; ++xi) {
      const double v = w.value_adu[yi * w.width + xi];
      if (v <= threshold_adu) continue;
      const double x = w.x0 + xi, y = w.y0 + yi;
      sum += v;
      sx += v * x;
      sy += v * y;
      sxx += v * x * x;
      syy += v * y * y;
      sxy += v * x * y;
      ++n;
    }
  Centroid c;
  if (n == 0 || !(sum > 0)) return c;
  c.x_px = sx / sum;
  c.y_px = sy / sum;
  c.flux_adu = sum;
  const double vxx = std::max(0.0, sxx / sum - c.x_px * c.x_px), vyy = std::max(0.0, syy / sum - c.y_px * c.y_px);
  const double vxy = sxy / sum - c.x_px * c.y_px;
  const double half_trace = 0.5 * (vxx + vyy), root = std::sqrt(0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy);
  const double major = half_trace + root, minor = half_trace - root;
  c.axis_ratio = minor > 1e-6 ? std::sqrt(major / minor) : (n > 1 ? 1e3 : 1.0);
  c.psf_sigma_px = std::sqrt(half_trace);
  c.minor_sigma_px = std::sqrt(std::max(0.0, minor));
  c.pixels = n;
  c.snr = sum / (w.noise_adu * std::sqrt(static_cast<double>(n)));
  c.ok = true;
  return c;
}

Centroid WindowedCentroid(const StarWindow& w, double x_start, double y_start, double weight_sigma_px) {
  Centroid c;
  c.x_px = x_start;
  c.y_px = y_start;
  const double inv_2s2 = 0.5 / (weight_sigma_px * weight_sigma_px);
  std::vector<double> wx(w.width), wy(w.height);
  for (int iteration = 0; iteration < 40; ++iteration) {
    for (int xi = 0; xi < w.width; ++xi) { const double d = w.x0 + xi - c.x_px; wx[xi] = std::exp(-d * d * inv_2s2); }
    for (int yi = 0; yi < w.height; ++yi) { const double d = w.y0 + yi - c.y_px; wy[yi] = std::exp(-d * d * inv_2s2); }
    double sw = 0, sdx = 0, sdy = 0;
    for (int yi = 0; yi < w.height; ++yi)
      for (int xi = 0; xi < w.width; ++xi) {
        const int k = yi * w.width + xi;
        if (!w.usable[k]) continue;
        const double wv = wx[xi] * wy[yi] * w.value_adu[k];
        sw += wv;
        sdx += wv * (w.x0 + xi - c.x_px);
        sdy += wv * (w.y0 + yi - c.y_px);
      }
    if (!(sw > 0)) return Centroid{};
    const double step_x = 2.0 * sdx / sw, step_y = 2.0 * sdy / sw;
    c.x_px += std::clamp(step_x, -1.0, 1.0);
    c.y_px += std::clamp(step_y, -1.0, 1.0);
    if (c.x_px < w.x0 - 0.5 || c.x_px > w.x0 + w.width - 0.5 || c.y_px < w.y0 - 0.5 || c.y_px > w.y0 + w.height - 0.5) {
      return Centroid{};
    }
    if (std::fabs(step_x) < 1e-6 && std::fabs(step_y) < 1e-6) {
      c.ok = true;
      break;
    }
  }
  c.psf_sigma_px = weight_sigma_px;
  return c;
}

Centroid PsfFitCentroid(const StarWindow& w, double x_start, double y_start, double sigma_start, double flux_start) {
  Eigen::Matrix<double, 5, 1> p;
  p << x_start, y_start, std::max(flux_start, 1e-3), std::clamp(sigma_start, 0.3, 8.0), 0.0;
  Profile1D px, py;
  std::vector<double> weights, trial_weights;  // of the accepted model, of the trial
  FitState state = Evaluate(w, p, nullptr, &weights, &px, &py);
  Centroid c;
  if (state.used < 6) return c;
  double lambda = 1e-4;
  bool converged = false;
  for (int iteration = 0; iteration < 50 && !converged; ++iteration) {
    Eigen::Matrix<double, 5, 5> a = state.hessian;
    for (int i = 0; i < 5; ++i) a(i, i) *= 1.0 + lambda;
    const Eigen::Matrix<double, 5, 1> step = a.ldlt().solve(state.gradient);
    if (!step.allFinite()) break;
    Eigen::Matrix<double, 5, 1> trial = p + step;
    trial[3] = std::clamp(trial[3], 0.15, 10.0);
    trial[2] = std::max(trial[2], 1e-6);
    // A barely damped Gauss-Newton step below the convergence tolerance: the parameters are
    // that close to the minimum, so take it and stop. (Judged by chi^2 under the previous
    // model's weights, such a step was often rejected at the level of the weights' change, and
    // the damping loop then spent ~2 more evaluations per star for the same solution.)
    if (lambda < 1e-2 && std::fabs(step[0]) < 2e-4 && std::fabs(step[1]) < 2e-4 && std::fabs(step[3]) < 1e-3) {
      p = trial;
      converged = true;
      break;
    }
    // Current and trial compared under the current model's weights.
    const FitState next = Evaluate(w, trial, &weights, &trial_weights, &px, &py);
    if (next.chi2 <= state.chi2_own * (1 + 1e-12)) {
      converged = (std::fabs(step[0]) < 2e-4 && std::fabs(step[1]) < 2e-4 && std::fabs(step[3]) < 1e-3) ||
                  state.chi2_own - next.chi2 < 1e-9 * state.chi2_own;
      p = trial;
      state = next;
      weights.swap(trial_weights);
      lambda = std::max(lambda * 0.1, 1e-9);
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) {  // no step lowers chi^2 any more: at the minimum to rounding
        converged = true;
        break;
      }
    }
  }
  // Fisher information at the solution (the Hessian of the last accepted evaluation, at most
  // the tolerance step away).
  const Eigen::Matrix<double, 5, 5> covariance = state.hessian.inverse();
  c.x_px = p[0];
  c.y_px = p[1];
  c.flux_adu = p[2];
  c.psf_sigma_px = p[3];
  const double vx = covariance(0, 0), vy = covariance(1, 1), vf = covariance(2, 2);
  c.sigma_px = std::sqrt(std::max(0.0, 0.5 * (vx + vy)));
  c.snr = vf > 0 ? p[2] / std::sqrt(vf) : 0.0;
  const bool inside = p[0] > w.x0 - 0.5 && p[0] < w.x0 + w.width - 0.5 && p[1] > w.y0 - 0.5 && p[1] < w.y0 + w.height - 0.5;
  c.ok = converged && inside && covariance.allFinite() && vx > 0 && vy > 0;
  return c;
}

}  // namespace starcal::detect
