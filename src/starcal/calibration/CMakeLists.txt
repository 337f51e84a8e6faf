# The applied calibration (starcal::Calibration): camera + temperature law + colour term + ground
# models, evaluated without Ceres. Flight side: core and camera only.
starcal_module(calibration
  SOURCES pixel_phase.cc refraction.cc ground_models.cc temperature_law.cc colour_term.cc calibration.cc
  DEPS starcal_camera starcal_core Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt)
