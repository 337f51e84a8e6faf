#pragma once
// The check of a plan (docs/planning.md): simulate the planned series with several noise draws
// (sim::SimulateSeries), calibrate each with the joint fit as `starcal calibrate` does, compare
// with the truth (calibrate::CompareWithTruth) and the observed scatter with the prediction.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "starcal/calibrate/accuracy.h"
#include "starcal/catalog/catalog.h"
#include "starcal/plan/plan.h"
#include "starcal/sim/simulator.h"

namespace starcal::plan {

struct MonteCarloOptions {
  // The series (its seed is the first draw's; draw k uses seed + k). Stars per frame and
  // centroid sigma of the plan are taken from it.
  sim::SimulationOptions simulation;
  int draws = 20;
  int distortion_degree = 5;         // of the plan and of the calibrations
  std::string scratch_dir;           // simulated series are written below it
};

// Predicted against obtained, RMS over the draws of (estimate - truth).
struct MonteCarloResult {
  PredictedAccuracy predicted;
  int draws = 0;
  Eigen::Vector2d principal_point_error_rms_um = Eigen::Vector2d::Zero();
  double focal_length_error_rms_um = 0;
  Eigen::Vector2d principal_point_error_mean_um = Eigen::Vector2d::Zero();  // bias
  double focal_length_error_mean_um = 0;
  double mapping_error_rms_um = 0;   // sqrt(mean over draws of the mapping RMS^2)
  // sqrt(mean over draws of the per-draw variance over frames of the attitude error about its
  // mean, after the best common rotation; N - 1 normalised), X Y Z.
  Eigen::Vector3d attitude_error_rms_arcsec = Eigen::Vector3d::Zero();
  double residual_rms_um = 0;        // mean over draws of the fit's residual RMS
  std::vector<calibrate::TruthComparison> per_draw;
};

// The planned manifest of a simulated series: its manifest with every frame's pointing_hint set
// to the true attitude and no detections (what `starcal plan` reads).
series::Manifest PlannedManifestOfSimulation(const std::string& simulation_dir);

// Runs the check. Throws OptionsError / SolveError.
MonteCarloResult RunMonteCarlo(const catalog::Catalog& catalog, const catalog::CatalogOptions& catalog_options,
                               const MonteCarloOptions& options);

}  // namespace starcal::plan
