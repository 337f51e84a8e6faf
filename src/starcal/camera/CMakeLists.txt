starcal_module(camera
  SOURCES sensor_geometry.cc sensor_cells.cc polynomial_distortion.cc brown_conrady.cc gauge.cc
          camera_model.cc camera_json.cc canonicalize.cc mapping_error.cc
  DEPS starcal_core Eigen3::Eigen nlohmann_json::nlohmann_json)
