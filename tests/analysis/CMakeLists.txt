starcal_test(test_analysis
  SOURCES field_fill_test.cc temperature_test.cc classes_accuracy_test.cc colour_model_test.cc
          analysis_series.cc
  DEPS starcal_analysis)
