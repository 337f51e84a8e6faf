starcal_test(test_calibrate
  SOURCES star_cost_test.cc joint_solver_test.cc calibration_truth_test.cc model_selection_test.cc frame_status_test.cc shards_test.cc synthetic_series.cc
  DEPS starcal_calibrate Ceres::ceres)  # star_cost_test: the internal Ceres cost
