# The installed package (docs/packaging.md): install into a fresh prefix, build downstream/
# against it alone, compare its pixel mapping with `starcal map`.
# Not in the sanitized build: its libraries carry ASan/UBSan/coverage instrumentation that a plain
# downstream project cannot link (the normal build runs the test).
if(TARGET starcal AND STARCAL_INSTALL AND NOT STARCAL_SANITIZE)
  add_test(NAME package_install_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/install_test ${CMAKE_CXX_COMPILER})
  set_tests_properties(package_install_test PROPERTIES TIMEOUT 300 LABELS package_install_test)
endif()
