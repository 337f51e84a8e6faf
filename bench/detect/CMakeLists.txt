add_executable(bench_detect bench_detect.cc)
target_link_libraries(bench_detect PRIVATE starcal_detect benchmark::benchmark benchmark::benchmark_main)

# Inputs and starcal's figures for scripts/compare_sextractor.py (source-extractor, sep).
add_executable(detect_compare_tool detect_compare_tool.cc)
target_link_libraries(detect_compare_tool PRIVATE starcal_detect)

# Issue 21: the matched-filter threshold against the 3x3 box sum on clipped 8-bit frames (a measurement).
add_executable(matched_filter_eval matched_filter_eval.cc ../../tests/detect/star_field.cc)
target_link_libraries(matched_filter_eval PRIVATE starcal_detect starcal_image Eigen3::Eigen)
target_compile_options(matched_filter_eval PRIVATE -O3)
