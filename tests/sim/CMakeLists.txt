starcal_test(test_sim_images
  SOURCES image_series_test.cc
  DEPS starcal_sim starcal_detect starcal_image)
# truth.json reader (no rendering, so also in the short sanitized suite).
starcal_test(test_sim_truth SOURCES truth_io_test.cc DEPS starcal_sim)
