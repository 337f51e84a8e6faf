starcal_module(plan
  SOURCES plan.cc plan_json.cc monte_carlo.cc design.cc
  DEPS starcal_analysis starcal_calibrate starcal_sim starcal_series starcal_catalog starcal_astrometry
       starcal_camera starcal_core Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt)
