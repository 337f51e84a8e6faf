starcal_module(calibrate
  SOURCES star_cost.cc joint_calibration.cc joint_solver_finish.cc joint_solver_solve.cc joint_normal_equations.cc joint_solver_shard.cc shards.cc shards_json.cc stepwise_calibration.cc frame_fit.cc frame_status.cc robust_stats.cc
          accuracy.cc calibration_io.cc refraction_model.cc refraction_search.cc
          ground_models.cc fixed_camera_attitudes.cc model_selection.cc
  DEPS starcal_calibration starcal_camera starcal_identify starcal_core nlohmann_json::nlohmann_json fmt::fmt
  PRIVATE_DEPS Ceres::ceres)  # Ceres only in the .cc files and internal/ headers
