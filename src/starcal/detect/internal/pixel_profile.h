#pragma once
// Internal to the detect module: the 1-D pixel-integrated Gaussian of the PSF fit and its
// derivatives (used by the fit, detect/centroid.cc, and the gain estimate, detect/gain_estimate.cc).
#include <algorithm>
#include <cmath>
#include <vector>

#include "starcal/detect/internal/gaussian.h"

namespace starcal::detect {

// 1-D pixel-integrated Gaussian profile of the window's pixels and its derivatives with
// respect to the centre c and the width s: g[i] = integral over pixel i.
struct Profile1D {
  std::vector<double> g, dg_dc, dg_ds;
  void Compute(int first_pixel, int count, double c, double s) {
    g.resize(count);
    dg_dc.resize(count);
    dg_ds.resize(count);
    const double inv_s = 1.0 / s;
    const double k = 0.5 * inv_s * inv_s;
    double u = first_pixel - 0.5 - c;  // lower edge of the first pixel, relative to the centre
    // Gaussian density at the edges u, u + 1, ...: exp(-k u^2) times ratios exp(-k (2u + 1))
    // that shrink by exp(-2k) per edge (3 exp calls instead of one per edge), when no factor
    // can overflow or underflow on the way; otherwise one exp per edge.
    const double u_far = std::max(std::fabs(u), std::fabs(u + count));
    const bool recurrence = k * (2.0 * u_far + 1.0) < 600.0 && k * u_far * u_far < 600.0;
    double density = std::exp(-k * u * u);
    double ratio = recurrence ? std::exp(-k * (2.0 * u + 1.0)) : 0.0;
    const double ratio_step = recurrence ? std::exp(-2.0 * k) : 0.0;
    double erf_lo = std::erf(u * inv_s * kInvSqrt2);
    double den_lo = kInvSqrt2Pi * inv_s * density;
    for (int i = 0; i < count; ++i) {
      const double u_hi = u + 1.0;
      if (recurrence) {
        density *= ratio;
        ratio *= ratio_step;
      } else {
        density = std::exp(-k * u_hi * u_hi);
      }
      const double erf_hi = std::erf(u_hi * inv_s * kInvSqrt2);
      const double den_hi = kInvSqrt2Pi * inv_s * density;
      g[i] = 0.5 * (erf_hi - erf_lo);
      dg_dc[i] = -(den_hi - den_lo);
      dg_ds[i] = -(u_hi * den_hi - u * den_lo) * inv_s;
      u = u_hi;
      erf_lo = erf_hi;
      den_lo = den_hi;
    }
  }
};

}  // namespace starcal::detect
