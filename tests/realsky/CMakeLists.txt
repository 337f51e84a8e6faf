# Real-sky validation: refraction budget (ERFA), hold-out cross-validation on simulated frames,
# and the 8 real tetra3 frames end to end (skipped when the shared data set is absent).
starcal_test(test_realsky_refraction
  SOURCES refraction_budget_test.cc
  DEPS PkgConfig::ERFA Eigen3::Eigen)
starcal_test(test_realsky_holdout
  SOURCES holdout_test.cc
  DEPS starcal_pipeline starcal_calibrate starcal_camera)
starcal_test(test_realsky_tetra3
  SOURCES tetra3_test.cc
  DEPS starcal_pipeline starcal_calibrate starcal_catalog starcal_series starcal_image)
starcal_test(test_realsky_refraction_estimate
  SOURCES refraction_estimate_test.cc
  DEPS starcal_pipeline starcal_calibrate starcal_camera PkgConfig::ERFA)
starcal_test(test_realsky_tetra3_no_focal
  SOURCES tetra3_no_focal_test.cc
  DEPS starcal_pipeline starcal_calibrate starcal_catalog starcal_series)
