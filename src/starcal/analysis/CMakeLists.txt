starcal_module(analysis
  SOURCES field_fill.cc regression.cc temperature.cc distortion_maps.cc attitude_accuracy.cc analyses.cc
          analyses_maps.cc colour_model.cc
  DEPS starcal_calibrate starcal_calibration starcal_camera starcal_core Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt)
