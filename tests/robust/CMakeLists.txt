# Robustness tests (issue 8): hostile skies, atomic outputs, resumption, determinism.
# The libFuzzer targets hang off this folder too (the top-level CMakeLists adds tests/*):
option(STARCAL_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
if(STARCAL_BUILD_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/fuzz ${PROJECT_BINARY_DIR}/fuzz)
endif()

starcal_test(test_robust_cli
  SOURCES cli_robustness_test.cc cli_support.cc
  DEPS nlohmann_json::nlohmann_json starcal_core)
target_compile_definitions(test_robust_cli PRIVATE
  STARCAL_DEFAULT_STELLARIUM_DIR="${STARCAL_STELLARIUM_DIR}")
if(TARGET starcal)
  add_dependencies(test_robust_cli starcal)
endif()

starcal_test(test_robust_hostile_sky
  SOURCES hostile_sky_test.cc
  DEPS starcal_pipeline starcal_sim starcal_calibrate starcal_catalog)

starcal_test(test_robust_resume
  SOURCES resume_test.cc
  DEPS starcal_pipeline)
