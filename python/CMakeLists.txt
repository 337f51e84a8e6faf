# The `starcal` Python module (pybind11): build/python/starcal.cpython-*.so, installed into
# lib/python3.X/dist-packages under the prefix (Debian's python3 searches it under /usr/local
# and /usr), tested by python/tests through ctest (docs/python.md).
pybind11_add_module(starcal_python MODULE module.cc bind_calibration.cc bind_detect.cc bind_pipeline.cc bind_shards.cc run_tables.cc)
set_target_properties(starcal_python PROPERTIES OUTPUT_NAME starcal
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(starcal_python PRIVATE starcal_calibration starcal_pipeline starcal_report fmt::fmt)
set(STARCAL_PYTHON_INSTALL_DIR "lib/python${PYTHON_VERSION_MAJOR}.${PYTHON_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS starcal_python LIBRARY DESTINATION ${STARCAL_PYTHON_INSTALL_DIR})

if(STARCAL_BUILD_TESTS AND TARGET starcal)
  set(_python_env
      "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
      "STARCAL_CLI=$<TARGET_FILE:starcal>"
      "STARCAL_SHARED_DIR=${STARCAL_SHARED_DIR}"
      "STARCAL_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
      "PYTHONDONTWRITEBYTECODE=1")
  if(STARCAL_SANITIZE)
    # An instrumented module in an uninstrumented python3: the ASan runtime is preloaded, leaks of
    # the interpreter itself are not reported.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-x86_64.so
                    OUTPUT_VARIABLE _asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND _python_env "LD_PRELOAD=${_asan_runtime}" "ASAN_OPTIONS=detect_leaks=0")
  endif()
  add_test(NAME python_bindings
           COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/python/tests)
  set_tests_properties(python_bindings PROPERTIES ENVIRONMENT "${_python_env}" TIMEOUT 600 LABELS python)
endif()
