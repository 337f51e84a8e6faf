starcal_test(test_plan
  SOURCES plan_test.cc design_test.cc
  DEPS starcal_plan starcal_sim starcal_calibrate starcal_catalog)
