add_executable(bench_calibrate bench_calibrate.cc ${PROJECT_SOURCE_DIR}/tests/calibrate/synthetic_series.cc)
target_include_directories(bench_calibrate PRIVATE ${PROJECT_SOURCE_DIR}/tests/calibrate)
target_link_libraries(bench_calibrate PRIVATE starcal_calibrate benchmark::benchmark benchmark::benchmark_main)
