add_executable(starcal
  starcal/main.cc starcal/common.cc starcal/run_simulate.cc starcal/run_identify.cc
  starcal/run_calibrate.cc starcal/run_map.cc starcal/run_analyse.cc starcal/run_export.cc starcal/run_report.cc starcal/run_detect.cc starcal/run_catalog.cc starcal/analysis_args.cc starcal/step_progress.cc starcal/run_plan.cc starcal/run_shard.cc starcal/detect_args.cc)
target_link_libraries(starcal PRIVATE starcal_calibration starcal_pipeline starcal_plan starcal_analysis starcal_export starcal_report CLI11::CLI11 fmt::fmt)
include(${PROJECT_SOURCE_DIR}/cmake/static_program.cmake)
starcal_link_static_deps(starcal)
if(STARCAL_INSTALL)
  install(TARGETS starcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
