# Identification tests. Lost-in-space tests are lis_*; guided matching adds its own below.
find_package(ZLIB REQUIRED)
add_library(lis_test_support STATIC lis_sky_helper.cc lis_campaign.cc)
target_link_libraries(lis_test_support PUBLIC starcal_identify starcal_catalog ZLIB::ZLIB)
target_compile_definitions(lis_test_support PRIVATE STARCAL_SHARED_DIR="${STARCAL_SHARED_DIR}"
  STARCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")

starcal_test(test_identify_lis
  SOURCES lis_unit_test.cc lis_simulated_test.cc lis_pattern_stars_test.cc lis_bands_test.cc
  DEPS lis_test_support)

starcal_test(test_identify_lis_real
  SOURCES lis_real_frames_test.cc
  DEPS lis_test_support starcal_detect starcal_image)

# The per-frame attitude solver of identify and calibrate, against simulated truth.
starcal_test(test_identify_attitude_solver
  SOURCES attitude_solver_test.cc
  DEPS starcal_identify)
