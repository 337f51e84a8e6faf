// Prediction of `starcal plan` against a Monte Carlo of the simulated series (docs/planning.md):
//   plan_monte_carlo [DRAWS] [SCRATCH_DIR]
// for the 72-frame OG-VT rotation series (10 deg step) and a 40-frame static series (4 s apart),
// prints predicted / obtained for x0, y0, f, the mapping error RMS and the attitude per axis.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/plan/monte_carlo.h"

using namespace starcal;

namespace {

void Report(const char* name, const plan::MonteCarloResult& r) {
  const auto& p = r.predicted;
  std::printf("%s: %d draws, %d frames, %d stars; residual RMS predicted %.4f obtained %.4f um\n", name, r.draws,
              p.frames, p.stars, p.residual_rms_um, r.residual_rms_um);
  std::printf("| quantity | predicted | obtained (RMS over draws) | predicted/obtained | mean error (bias) |\n");
  std::printf("|---|---|---|---|---|\n");
  auto row = [](const char* q, double pred, double obt, double bias) {
    std::printf("| %s | %.5g | %.5g | %.3f | %s |\n", q, pred, obt, pred / obt,
                std::isnan(bias) ? "" : fmt::format("{:.3g}", bias).c_str());
  };
  row("x0 (um)", p.principal_point_sigma_um.x(), r.principal_point_error_rms_um.x(), r.principal_point_error_mean_um.x());
  row("y0 (um)", p.principal_point_sigma_um.y(), r.principal_point_error_rms_um.y(), r.principal_point_error_mean_um.y());
  row("f (um)", p.focal_length_sigma_um, r.focal_length_error_rms_um, r.focal_length_error_mean_um);
  row("mapping error RMS (um)", p.mapping_error_rms_um, r.mapping_error_rms_um, NAN);
  const char* axes[3] = {"attitude X (arcsec)", "attitude Y (arcsec)", "attitude Z (arcsec)"};
  for (int a = 0; a < 3; ++a) row(axes[a], p.attitude_sigma_arcsec[a], r.attitude_error_rms_arcsec[a], NAN);
  std::printf("(attitude marginal, calibration uncertainty included: %.4f %.4f %.4f arcsec)\n\n",
              p.attitude_sigma_marginal_arcsec.x(), p.attitude_sigma_marginal_arcsec.y(),
              p.attitude_sigma_marginal_arcsec.z());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const int draws = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::string scratch = argc > 2 ? argv[2] : (std::filesystem::temp_directory_path() / "starcal_plan_mc").string();
  const std::string distortion = std::getenv("PLAN_MC_DISTORTION") ? std::getenv("PLAN_MC_DISTORTION") : "brown_conrady";
  try {
    const catalog::Catalog cat = catalog::Catalog::Load(catalog::CatalogOptions());
    plan::MonteCarloOptions rot;
    rot.simulation.frames = 72;                // OG-VT defaults: 10 deg step, 8 s, 300 stars, 0.3 um
    rot.simulation.focal_slope_um_per_c = 0;   // one f per series, as planned
    rot.simulation.distortion = distortion;
    rot.draws = draws;
    rot.scratch_dir = scratch + "/rotation";
    Report("72-frame OG-VT rotation series", plan::RunMonteCarlo(cat, catalog::CatalogOptions(), rot));
    plan::MonteCarloOptions st = rot;
    st.simulation.mode = sim::ShootingMode::kStatic;
    st.simulation.frames = 40;
    st.simulation.frame_interval_s = 4.0;
    st.scratch_dir = scratch + "/static";
    Report("40-frame OG-VT static series", plan::RunMonteCarlo(cat, catalog::CatalogOptions(), st));
    std::filesystem::remove_all(scratch);
  } catch (const Error& e) {
    std::fprintf(stderr, "plan_monte_carlo: %s\n", e.what());
    return 1;
  }
  return 0;
}
