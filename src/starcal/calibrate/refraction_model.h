#pragma once
// Atmospheric refraction estimated from the stars themselves, for ground frames whose site or
// weather is unknown (the manifest has no `site`, so the apparent places are geocentric).
//
// Model: every frame of the fit shares one zenith direction z (unit vector, ICRS axes: one site
// and one epoch, or an epoch spread short enough for z not to move) and one refraction law
//     dzeta = A tan(zeta) + B tan^3(zeta)          (zeta: zenith distance, dzeta: lift, rad)
// (the two-constant form of ERFA's eraRefco / eraAtioq). A star at the unit vector d is seen
// displaced towards the zenith by dzeta, to first order in dzeta:
//     d' = d + k(c) (z - c d),   c = z.d = cos(zeta),   k = (A + B tan^2 zeta) / c
// (|z - c d| = sin zeta, so the displacement is dzeta along the great circle to the zenith).
// d' is not normalised: the camera projection X/Z does not depend on the length of d', and the
// neglected second-order terms are below 1e-7 rad x A (< 0.01" for A ~ 60").
// SPEC section 3: the refracted direction stays in ICRS axes, so attitudes keep their meaning.
// Its Ceres cost function (internal to the module) is in internal/refracted_star_cost.h.
#include <Eigen/Core>

#include <string>

namespace starcal::calibrate {

// Options of the refraction estimate of the joint fit (JointOptions::refraction).
struct RefractionFitOptions {
  bool estimate = false;        // fit z and A (and B) jointly with the camera and attitudes
  bool fit_b = false;           // also fit B (the tan^3 term); else B stays at b_start_arcsec
  // Start of the zenith (unit vector, ICRS axes); zero = search the sphere (refraction_search.h).
  Eigen::Vector3d zenith_start_icrs = Eigen::Vector3d::Zero();
  double a_start_arcsec = 0.0;  // start of A (arcsec); 0 = from the search (or 58" with a start)
  double b_start_arcsec = 0.0;  // start (or fixed value) of B (arcsec)
  double min_elevation_deg = 5.0;  // search: every used star must lie above this elevation
  int search_points = 6000;     // search: candidate zeniths on the sphere
  bool IsValid(std::string* error) const;
};

// A refraction law with its zenith, as estimated (or given).
struct RefractionEstimate {
  bool estimated = false;                        // false: no refraction applied
  Eigen::Vector3d zenith_icrs = Eigen::Vector3d::UnitZ();  // unit vector, ICRS axes
  double a_rad = 0.0, b_rad = 0.0;               // constants of dzeta = A tan z + B tan^3 z (rad)
  double sigma_a_rad = 0.0, sigma_b_rad = 0.0;   // 1-sigma (0 when not estimated / fixed)
  double sigma_zenith_rad = 0.0;                 // 1-sigma of the zenith direction (rad, RMS of
                                                 // the two tangent axes)
  // The refracted direction of a unit vector d (ICRS axes), normalised. d itself when not
  // estimated or when d is at or below the horizon of z.
  Eigen::Vector3d Apply(const Eigen::Vector3d& direction_icrs) const;
  // Refraction lift dzeta (rad) at the elevation elevation_rad (above the horizon of z).
  double LiftRad(double elevation_rad) const;
  // Right ascension in [0, 360) and declination (deg) of the zenith, ICRS axes.
  double ZenithRaDeg() const;
  double ZenithDecDeg() const;
};

// d' = d + k (z - c d) (unnormalised) and its derivatives with respect to z (3x3), A and B.
// Returns false at or below the horizon (c <= 1e-3), leaving d' = d and zero derivatives.
bool RefractedDirection(const Eigen::Vector3d& d, const Eigen::Vector3d& z, double a_rad, double b_rad,
                        Eigen::Vector3d* refracted, Eigen::Matrix3d* d_dz = nullptr,
                        Eigen::Vector3d* d_da = nullptr, Eigen::Vector3d* d_db = nullptr);

}  // namespace starcal::calibrate
