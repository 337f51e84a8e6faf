#pragma once
// The refraction estimate of the joint fit: its options and the cost of one star with refraction
// estimated. The law itself, its evaluation and the estimate's values: calibration/refraction.h.
#include <Eigen/Core>

#include <string>

#include "starcal/calibration/refraction.h"

namespace starcal::calibrate {

using ::starcal::RefractedDirection;
using ::starcal::RefractionEstimate;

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

}  // namespace starcal::calibrate
