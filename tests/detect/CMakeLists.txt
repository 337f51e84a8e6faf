starcal_test(test_detect
  SOURCES accuracy_test.cc clipped_frames_test.cc detect_test.cc gain_test.cc outlier_test.cc outlier_20mp_test.cc bad_pixels_test.cc segment_test.cc star_field.cc
  DEPS starcal_detect Eigen3::Eigen)
