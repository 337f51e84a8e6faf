# distortion_test uses the header-only ceres/jet.h (autodiff) only: the flight build
# (STARCAL_FLIGHT_ONLY, no Ceres library) takes it from /usr/include (libceres-dev).
starcal_test(test_camera
  SOURCES distortion_test.cc camera_model_test.cc gauge_test.cc canonicalize_test.cc
          mapping_error_test.cc camera_json_test.cc parity_test.cc
  DEPS starcal_camera $<TARGET_NAME_IF_EXISTS:Ceres::ceres>)
