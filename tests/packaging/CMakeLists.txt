# The installed package (docs/packaging.md): install into a fresh prefix, build downstream/
# against it alone, compare its pixel mapping with `starcal map`.
if(TARGET starcal AND STARCAL_INSTALL)
  add_test(NAME package_install_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/install_test ${CMAKE_CXX_COMPILER})
  set_tests_properties(package_install_test PROPERTIES TIMEOUT 300 LABELS package_install_test)
endif()
