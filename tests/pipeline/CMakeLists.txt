# Pipeline tests: detection of whole manifests, end to end from rendered images.
starcal_test(test_pipeline_images
  SOURCES images_end_to_end_test.cc
  DEPS starcal_pipeline starcal_sim starcal_calibrate)
starcal_test(test_pipeline_run
  SOURCES run_test.cc parity_test.cc
  DEPS starcal_pipeline starcal_sim)
starcal_test(test_pipeline_hints
  SOURCES hints_test.cc
  DEPS starcal_pipeline starcal_sim)
starcal_test(test_pipeline_hot_pixels
  SOURCES hot_pixel_series_test.cc ../detect/star_field.cc
  DEPS starcal_pipeline Eigen3::Eigen)
starcal_test(test_pipeline_fixed_pattern
  SOURCES fixed_pattern_series_test.cc ../detect/star_field.cc
  DEPS starcal_pipeline Eigen3::Eigen)
