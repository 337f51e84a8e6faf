# Lost-in-space identification: database build time/size and time per frame after detection.
find_package(ZLIB REQUIRED)
add_executable(bench_lost_in_space bench_lost_in_space.cc
  ${PROJECT_SOURCE_DIR}/tests/identify/lis_sky_helper.cc)
target_include_directories(bench_lost_in_space PRIVATE ${PROJECT_SOURCE_DIR}/tests/identify)
target_compile_definitions(bench_lost_in_space PRIVATE
  STARCAL_SHARED_DIR="${STARCAL_SHARED_DIR}" STARCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(bench_lost_in_space PRIVATE starcal_identify starcal_catalog ZLIB::ZLIB
  benchmark::benchmark_main)

# Lost-in-space with no focal length over the scale-band databases: a timed program.
add_executable(bench_lis_no_focal bench_lis_no_focal.cc
  ${PROJECT_SOURCE_DIR}/tests/identify/lis_sky_helper.cc ${PROJECT_SOURCE_DIR}/tests/identify/lis_campaign.cc)
target_include_directories(bench_lis_no_focal PRIVATE ${PROJECT_SOURCE_DIR}/tests/identify)
target_compile_definitions(bench_lis_no_focal PRIVATE
  STARCAL_SHARED_DIR="${STARCAL_SHARED_DIR}" STARCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(bench_lis_no_focal PRIVATE starcal_identify starcal_catalog ZLIB::ZLIB)
