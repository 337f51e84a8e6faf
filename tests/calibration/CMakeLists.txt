starcal_test(test_calibration
  SOURCES calibration_test.cc
  DEPS starcal_calibration)
