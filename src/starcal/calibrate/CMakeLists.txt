starcal_module(calibrate
  SOURCES star_cost.cc joint_calibration.cc joint_solver_finish.cc stepwise_calibration.cc frame_fit.cc robust_stats.cc
          accuracy.cc calibration_io.cc refraction_model.cc refraction_search.cc
          pixel_phase.cc ground_models.cc fixed_camera_attitudes.cc model_selection.cc
  DEPS starcal_camera starcal_identify starcal_core Ceres::ceres nlohmann_json::nlohmann_json fmt::fmt)
