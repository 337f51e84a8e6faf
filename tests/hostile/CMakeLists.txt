# Hostile inputs (issue 20): the starcal program on special files, memory bombs, bad manifests
# and failing commands, each run with a 10 s alarm and a 200 MiB address-space limit; and the
# library's input checks (manifest keys, CSV BOM, output sets) directly.
find_package(ZLIB REQUIRED)
starcal_test(test_hostile
  SOURCES hostile_cli_test.cc hostile_library_test.cc run_limited.cc
  DEPS starcal_series starcal_camera starcal_image starcal_core nlohmann_json::nlohmann_json ZLIB::ZLIB)
target_compile_definitions(test_hostile PRIVATE STARCAL_PROGRAM="$<TARGET_FILE:starcal>")
add_dependencies(test_hostile starcal)
