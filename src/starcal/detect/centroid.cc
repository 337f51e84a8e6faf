#include "starcal/detect/centroid.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "starcal/detect/internal/target_clones.h"
#include "starcal/detect/internal/gaussian.h"
#include "starcal/detect/internal/pixel_profile.h"

namespace starcal::detect {
namespace {

struct FitState {
  Eigen::Matrix<double, 5, 5> hessian;  // J^T W J (Fisher matrix of the parameters)
  Eigen::Matrix<double, 5, 1> gradient; // J^T W r
  double chi2 = 0.0;      // with the given weights
  double chi2_own = 0.0;  // with the weights of this model itself
  int used = 0;
};

// The window's per-pixel inputs of one evaluation, flattened row-major: the x and y profiles
// repeated per pixel, the values and a 0/1 mask of usable pixels.
struct PixelArrays {
  std::vector<double> gx, dgx, sgx, gy, dgy, sgy, value, mask, own_weight;
  int used = 0;  // pixels with mask 1
};

// Sums of the normal equations over n pixels (lower triangle of J^T W J in `hessian`, h00 h10
// h11 h20 h21 h22 h30 h31 h32 h33 h40 h41 h42 h43 h44; J^T W r in `gradient`), chi^2 with
// `weight_in` and with this model's own weights mask / (noise^2 + star / gain), which are
// written to `weight_out`. Compiled for AVX-512, AVX2 and the baseline (picked at run time).
STARCAL_TARGET_CLONES("avx512f", "avx2", "default") void AccumulatePixels(
    int n, const PixelArrays& a, const double* weight_in, double* weight_out, double flux, double background,
    double noise2, double inv_gain, double* hessian, double* gradient, double* chi2_out, double* chi2_own_out) {
  const double *gx = a.gx.data(), *dgx = a.dgx.data(), *sgx = a.sgx.data(), *gy = a.gy.data();
  const double *dgy = a.dgy.data(), *sgy = a.sgy.data(), *value = a.value.data(), *mask = a.mask.data();
  double h00 = 0, h10 = 0, h11 = 0, h20 = 0, h21 = 0, h22 = 0, h30 = 0, h31 = 0, h32 = 0, h33 = 0;
  double h40 = 0, h41 = 0, h42 = 0, h43 = 0, h44 = 0, g0 = 0, g1 = 0, g2 = 0, g3 = 0, g4 = 0, chi2 = 0, chi2_own = 0;
#pragma omp simd reduction(+ : h00, h10, h11, h20, h21, h22, h30, h31, h32, h33, h40, h41, h42, h43, h44, g0, g1, g2, \
                               g3, g4, chi2, chi2_own)
  for (int k = 0; k < n; ++k) {
    const double shape = gx[k] * gy[k];
    const double star = flux * shape;
    const double own_weight = mask[k] / (noise2 + std::max(star, 0.0) * inv_gain);
    const double weight = weight_in[k];
    weight_out[k] = own_weight;
    const double residual = value[k] - (star + background);
    chi2_own += own_weight * residual * residual;
    const double j0 = flux * dgx[k] * gy[k], j1 = flux * gx[k] * dgy[k], j2 = shape;
    const double j3 = flux * (sgx[k] * gy[k] + gx[k] * sgy[k]);
    const double w0 = weight * j0, w1 = weight * j1, w2 = weight * j2, w3 = weight * j3;
    h00 += w0 * j0; h10 += w1 * j0; h11 += w1 * j1; h20 += w2 * j0; h21 += w2 * j1; h22 += w2 * j2;
    h30 += w3 * j0; h31 += w3 * j1; h32 += w3 * j2; h33 += w3 * j3;
    h40 += w0; h41 += w1; h42 += w2; h43 += w3; h44 += weight;
    g0 += w0 * residual; g1 += w1 * residual; g2 += w2 * residual; g3 += w3 * residual; g4 += weight * residual;
    chi2 += weight * residual * residual;
  }
  const double h[15] = {h00, h10, h11, h20, h21, h22, h30, h31, h32, h33, h40, h41, h42, h43, h44};
  std::copy(h, h + 15, hessian);
  gradient[0] = g0; gradient[1] = g1; gradient[2] = g2; gradient[3] = g3; gradient[4] = g4;
  *chi2_out = chi2;
  *chi2_own_out = chi2_own;
}

// Parameters p = (x, y, flux, sigma, background). The normal equations use the per-pixel
// weights `weights_in` (from the previous accepted model; null: this model's own), and the
// weights of this model, 1 / (noise^2 + star / gain), are written to `weights_out`. Keeping
// the weights fixed within a step makes chi^2 comparable between the current and the trial
// parameters (iteratively re-weighted least squares). `a` holds the window's values and mask
// (filled by the caller); the profiles are written into it here.
FitState Evaluate(const StarWindow& w, const Eigen::Matrix<double, 5, 1>& p, const std::vector<double>* weights_in,
                  std::vector<double>* weights_out, Profile1D* px, Profile1D* py, PixelArrays* a) {
  px->Compute(w.x0, w.width, p[0], p[3]);
  py->Compute(w.y0, w.height, p[1], p[3]);
  const int n = w.width * w.height;
  for (int yi = 0; yi < w.height; ++yi) {
    const size_t row = static_cast<size_t>(yi) * w.width;
    std::copy(px->g.begin(), px->g.end(), a->gx.begin() + row);
    std::copy(px->dg_dc.begin(), px->dg_dc.end(), a->dgx.begin() + row);
    std::copy(px->dg_ds.begin(), px->dg_ds.end(), a->sgx.begin() + row);
    std::fill_n(a->gy.begin() + row, w.width, py->g[yi]);
    std::fill_n(a->dgy.begin() + row, w.width, py->dg_dc[yi]);
    std::fill_n(a->sgy.begin() + row, w.width, py->dg_ds[yi]);
  }
  const double noise2 = w.noise_adu * w.noise_adu;
  const double inv_gain = w.gain_e_per_adu > 0 ? 1.0 / w.gain_e_per_adu : 0.0;
  const double flux = p[2], background = p[4];
  weights_out->resize(n);
  const double* weight_in = nullptr;
  if (weights_in != nullptr) {
    weight_in = weights_in->data();
  } else {  // this model's own weights
    for (int k = 0; k < n; ++k)
      a->own_weight[k] = a->mask[k] / (noise2 + std::max(flux * a->gx[k] * a->gy[k], 0.0) * inv_gain);
    weight_in = a->own_weight.data();
  }
  double h[15], g[5];
  FitState s;
  AccumulatePixels(n, *a, weight_in, weights_out->data(), flux, background, noise2, inv_gain, h, g, &s.chi2,
                   &s.chi2_own);
  s.hessian << h[0], h[1], h[3], h[6], h[10],  //
      h[1], h[2], h[4], h[7], h[11],           //
      h[3], h[4], h[5], h[8], h[12],           //
      h[6], h[7], h[8], h[9], h[13],           //
      h[10], h[11], h[12], h[13], h[14];
  s.gradient << g[0], g[1], g[2], g[3], g[4];
  s.used = a->used;
  return s;
}

}  // namespace

Centroid FirstMomentCentroid(const StarWindow& w, double threshold_adu) {
  double sum = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int n = 0;
  for (int yi = 0; yi < w.height; ++yi)
    for (int xi = 0; xi < w.width; ++xi) {
      const double v = w.value_adu[yi * w.width + xi];
      if (v <= threshold_adu || !w.usable[yi * w.width + xi]) continue;  // saturated / masked: left out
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

Centroid PsfFitCentroid(const StarWindow& w, double x_start, double y_start, double sigma_start, double flux_start,
                        bool single_step) {
  Eigen::Matrix<double, 5, 1> p;
  p << x_start, y_start, std::max(flux_start, 1e-3), std::clamp(sigma_start, 0.3, 8.0), 0.0;
  Profile1D px, py;
  // Of the accepted model, of the trial; with the pixel arrays reused by a thread's fits.
  thread_local std::vector<double> weights, trial_weights;
  const int n = w.width * w.height;
  thread_local PixelArrays arrays;
  arrays.used = 0;
  for (std::vector<double>* v : {&arrays.gx, &arrays.dgx, &arrays.sgx, &arrays.gy, &arrays.dgy, &arrays.sgy, &arrays.value,
                                 &arrays.mask, &arrays.own_weight})
    v->resize(n);
  for (int k = 0; k < n; ++k) {
    arrays.mask[k] = w.usable[k] ? 1.0 : 0.0;
    arrays.value[k] = w.usable[k] ? w.value_adu[k] : 0.0;
    arrays.used += w.usable[k] ? 1 : 0;
  }
  FitState state = Evaluate(w, p, nullptr, &weights, &px, &py, &arrays);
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
    if (single_step || (lambda < 1e-2 && std::fabs(step[0]) < 2e-4 && std::fabs(step[1]) < 2e-4 && std::fabs(step[3]) < 1e-3)) {
      p = trial;
      converged = true;
      break;
    }
    // Current and trial compared under the current model's weights.
    const FitState next = Evaluate(w, trial, &weights, &trial_weights, &px, &py, &arrays);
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
  c.background_adu = p[4];
  const double vx = covariance(0, 0), vy = covariance(1, 1), vf = covariance(2, 2);
  c.sigma_px = std::sqrt(std::max(0.0, 0.5 * (vx + vy)));
  c.snr = vf > 0 ? p[2] / std::sqrt(vf) : 0.0;
  const bool inside = p[0] > w.x0 - 0.5 && p[0] < w.x0 + w.width - 0.5 && p[1] > w.y0 - 0.5 && p[1] < w.y0 + w.height - 0.5;
  c.ok = converged && inside && covariance.allFinite() && vx > 0 && vy > 0;
  return c;
}

}  // namespace starcal::detect
