cmake_minimum_required(VERSION 3.20)
project(starcal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Optimisation of Release builds; the sanitized build passes its own (-O1, Makefile SAN_OPT).
set(STARCAL_RELEASE_FLAGS "-O2 -DNDEBUG" CACHE STRING "Compiler flags of a Release build")
set(CMAKE_CXX_FLAGS_RELEASE "${STARCAL_RELEASE_FLAGS}")

option(STARCAL_SANITIZE "Build with ASan + UBSan" OFF)
option(STARCAL_BUILD_TESTS "Build the unit tests" ON)
option(STARCAL_BUILD_BENCH "Build the benchmarks" ON)
if(STARCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)

# Where the shared data set lives (tests skip what needs it when it is absent).
set(STARCAL_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with the shared data set")
set(STARCAL_STELLARIUM_DIR "/usr/share/stellarium/stars/default" CACHE PATH "Stellarium star files")

# starcal_module(NAME SOURCES ... DEPS ...): one library target per module.
function(starcal_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(starcal_${name} STATIC ${M_SOURCES})
  target_include_directories(starcal_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(starcal_${name} PUBLIC ${M_DEPS})
  target_compile_definitions(starcal_${name} PUBLIC
    STARCAL_VERSION="${PROJECT_VERSION}"
    STARCAL_DEFAULT_STELLARIUM_DIR="${STARCAL_STELLARIUM_DIR}")
endfunction()

# Modules, lowest layer first. A higher module may link lower ones only.
foreach(_module core catalog astrometry camera calibration image detect identify series sim calibrate analysis pipeline export report)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/starcal/${_module}/CMakeLists.txt)
    add_subdirectory(src/starcal/${_module})
  endif()
endforeach()
if(EXISTS ${CMAKE_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()

if(STARCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # starcal_test(NAME SOURCES ... DEPS ...): one GoogleTest executable, registered with ctest.
  function(starcal_test name)
    cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      STARCAL_SHARED_DIR="${STARCAL_SHARED_DIR}"
      STARCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      STARCAL_BINARY_DIR="${CMAKE_BINARY_DIR}")
    include(GoogleTest)
    # LABELS: the executable, so that `ctest -L` can run the tests of chosen executables.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${name})
  endfunction()
  add_subdirectory(tests)
endif()

if(STARCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Python bindings (python/, docs/python.md): Debian's pybind11-dev and python3-dev. Debian's
# python3 (with python3-numpy) is preferred over another python3 found first on the PATH.
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "python3 of the Python module and its tests")
endif()
find_package(pybind11 2.6 CONFIG QUIET)
option(STARCAL_BUILD_PYTHON "Build the Python module (needs pybind11-dev)" ${pybind11_FOUND})
if(STARCAL_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "STARCAL_BUILD_PYTHON=ON but pybind11 was not found (apt-get install pybind11-dev python3-dev)")
  endif()
  add_subdirectory(python)
else()
  message(STATUS "starcal: Python module not built (pybind11 not found: apt-get install pybind11-dev python3-dev)")
endif()
