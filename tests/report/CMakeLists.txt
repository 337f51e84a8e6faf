starcal_test(report_data_test SOURCES report_data_test.cc DEPS starcal_report)
starcal_test(report_page_test SOURCES report_page_test.cc DEPS starcal_report)
starcal_test(report_accuracy_table_test SOURCES accuracy_table_test.cc DEPS starcal_report)
starcal_test(report_analysis_figures_test SOURCES analysis_figures_test.cc DEPS starcal_report)
target_compile_definitions(report_page_test PRIVATE STARCAL_TEST_PLOTLY_JS="${STARCAL_PLOTLY_JS}")

# The report in headless Chromium: every figure drawn, no console errors (skipped, exit 77, when
# /usr/bin/chromium or plotly.min.js is absent).
if(TARGET starcal)
  add_test(NAME report_browser_test
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/report_screenshot_test.sh $<TARGET_FILE:starcal>
                   ${CMAKE_CURRENT_BINARY_DIR}/browser_test)
  set_tests_properties(report_browser_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                       ENVIRONMENT "STARCAL_PLOTLY_JS=${STARCAL_PLOTLY_JS}")
endif()
