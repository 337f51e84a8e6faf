# The HTML report (report.html with Plotly.js inlined). plotly.min.js is installed from the
# npm registry by scripts/install-js-deps.sh; its path is compiled in as the default.
set(STARCAL_PLOTLY_JS "${PROJECT_SOURCE_DIR}/third_party/js/node_modules/plotly.js-dist-min/plotly.min.js"
    CACHE FILEPATH "plotly.min.js inlined into report.html (scripts/install-js-deps.sh)")
starcal_module(report
  SOURCES report.cc report_data.cc report_inputs.cc report_figures.cc report_maps.cc report_tables.cc accuracy_table.cc plan_report.cc analysis_figures.cc
  DEPS starcal_camera starcal_core nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(starcal_report PRIVATE STARCAL_DEFAULT_PLOTLY_JS="${STARCAL_PLOTLY_JS}")
