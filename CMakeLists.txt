cmake_minimum_required(VERSION 3.20)
project(starcal VERSION 0.1.0 LANGUAGES C CXX)

# Top level (a build of starcal itself) or a subproject of a parent's add_subdirectory(starcal)
# (docs/packaging.md). CMake 3.21's PROJECT_IS_TOP_LEVEL, for the 3.20 minimum.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(STARCAL_IS_TOP_LEVEL ON)
else()
  set(STARCAL_IS_TOP_LEVEL OFF)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(STARCAL_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Optimisation of Release builds; the sanitized build passes its own (-O1, Makefile SAN_OPT).
set(STARCAL_RELEASE_FLAGS "-O2 -DNDEBUG" CACHE STRING "Compiler flags of a Release build")
set(CMAKE_CXX_FLAGS_RELEASE "${STARCAL_RELEASE_FLAGS}")

option(STARCAL_SANITIZE "Build with ASan + UBSan" OFF)
# Tests, benchmarks (and the fuzz targets, tests/robust) only when starcal is the top level.
option(STARCAL_BUILD_TESTS "Build the unit tests" ${STARCAL_IS_TOP_LEVEL})
option(STARCAL_BUILD_BENCH "Build the benchmarks" ${STARCAL_IS_TOP_LEVEL})
# Only the flight-side modules (core catalog camera image detect identify) and their tests:
# no Ceres, no CLI (the aarch64 build, cmake/aarch64-linux-gnu.cmake, docs/packaging.md).
option(STARCAL_FLIGHT_ONLY "Build only the flight-side modules and their tests" OFF)
set(STARCAL_FLIGHT_MODULES core catalog camera calibration image detect identify)
option(STARCAL_INSTALL "Install rules (headers, libraries, CLI, CMake package)" ON)
if(STARCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# The dependencies of the library: the same list is found again by the installed package
# (cmake/starcalConfig.cmake.in); keep the two in step.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
if(NOT STARCAL_FLIGHT_ONLY)
  find_package(Ceres REQUIRED)
  find_package(CLI11 REQUIRED)
endif()
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)  # file checksums (core/atomic_file)
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(ZLIB REQUIRED)

# Where the shared data set lives (tests skip what needs it when it is absent).
set(STARCAL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Folder with the shared data set")
set(STARCAL_STELLARIUM_DIR "/usr/share/stellarium/stars/default" CACHE PATH "Stellarium star files")
# Compiled into starcal's own targets only (a directory property: never exported to a project
# that links starcal, and no starcal header needs them): the version string and the default
# Stellarium folder of catalog::LoadCatalog (docs/packaging.md).
add_compile_definitions(
  STARCAL_VERSION="${PROJECT_VERSION}"
  STARCAL_DEFAULT_STELLARIUM_DIR="${STARCAL_STELLARIUM_DIR}")

include(GNUInstallDirs)
set(STARCAL_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/starcal)
set(STARCAL_MODULE_TARGETS)

# starcal_module(NAME SOURCES ... DEPS ... [PRIVATE_DEPS ...]): one library target per module,
# starcal_NAME (alias and exported name starcal::NAME). Its public headers (src/starcal/NAME/*.h,
# not those under internal/) are installed as include/starcal/NAME/.
function(starcal_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(starcal_${name} STATIC ${M_SOURCES})
  add_library(starcal::${name} ALIAS starcal_${name})
  set_target_properties(starcal_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(starcal_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(starcal_${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  # A global property: the function runs in each module's own directory scope.
  set_property(GLOBAL APPEND PROPERTY STARCAL_MODULE_TARGETS starcal_${name})
  if(STARCAL_INSTALL)
    install(TARGETS starcal_${name} EXPORT starcalTargets
            ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/starcal/${name}
            FILES_MATCHING PATTERN "*.h" PATTERN "internal" EXCLUDE)
  endif()
endfunction()

# Modules, lowest layer first. A higher module may link lower ones only.
set(_modules core catalog astrometry camera calibration image detect identify series sim calibrate analysis plan pipeline export report)
if(STARCAL_FLIGHT_ONLY)
  set(_modules ${STARCAL_FLIGHT_MODULES})
endif()
foreach(_module ${_modules})
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/starcal/${_module}/CMakeLists.txt)
    add_subdirectory(src/starcal/${_module})
  endif()
endforeach()

# starcal::starcal: the whole library (every module), with the umbrella header starcal/starcal.h.
# (The target is starcal_library: `starcal` is the CLI.)
add_library(starcal_library INTERFACE)
add_library(starcal::starcal ALIAS starcal_library)
set_target_properties(starcal_library PROPERTIES EXPORT_NAME starcal)
get_property(_starcal_module_targets GLOBAL PROPERTY STARCAL_MODULE_TARGETS)
target_link_libraries(starcal_library INTERFACE ${_starcal_module_targets})

if(NOT STARCAL_FLIGHT_ONLY AND EXISTS ${PROJECT_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()

if(STARCAL_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS starcal_library EXPORT starcalTargets)
  if(NOT STARCAL_FLIGHT_ONLY)
    install(FILES ${PROJECT_SOURCE_DIR}/src/starcal/starcal.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/starcal)
  endif()
  install(EXPORT starcalTargets NAMESPACE starcal:: DESTINATION ${STARCAL_INSTALL_CMAKEDIR})
  set(STARCAL_PACKAGE_FLIGHT_ONLY ${STARCAL_FLIGHT_ONLY})  # read by starcalConfig.cmake.in
  configure_package_config_file(cmake/starcalConfig.cmake.in ${PROJECT_BINARY_DIR}/starcalConfig.cmake
                                INSTALL_DESTINATION ${STARCAL_INSTALL_CMAKEDIR})
  # 0.x: a minor version may change the API, so a request for 0.1 takes 0.1.* only.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/starcalConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/starcalConfig.cmake ${PROJECT_BINARY_DIR}/starcalConfigVersion.cmake
          DESTINATION ${STARCAL_INSTALL_CMAKEDIR})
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
      STARCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      STARCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
    include(GoogleTest)
    # LABELS: the executable, so that `ctest -L` can run the tests of chosen executables.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${name})
  endfunction()
  add_subdirectory(tests)
endif()

if(STARCAL_BUILD_BENCH AND NOT STARCAL_FLIGHT_ONLY)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Python bindings (python/, docs/python.md): Debian's pybind11-dev and python3-dev. Debian's
# python3 (with python3-numpy) is preferred over another python3 found first on the PATH. Not in
# a flight-only build: the module links the pipeline (and a cross build has no target python).
if(STARCAL_FLIGHT_ONLY)
  message(STATUS "starcal: Python module not built (flight-only build)")
elseif(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "python3 of the Python module and its tests")
endif()
if(NOT STARCAL_FLIGHT_ONLY)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
option(STARCAL_BUILD_PYTHON "Build the Python module (needs pybind11-dev)" ${pybind11_FOUND})
if(STARCAL_BUILD_PYTHON AND STARCAL_FLIGHT_ONLY)
  message(FATAL_ERROR "STARCAL_BUILD_PYTHON=ON in a flight-only build: the module needs the pipeline")
elseif(STARCAL_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "STARCAL_BUILD_PYTHON=ON but pybind11 was not found (apt-get install pybind11-dev python3-dev)")
  endif()
  add_subdirectory(python)
elseif(NOT STARCAL_FLIGHT_ONLY)
  message(STATUS "starcal: Python module not built (pybind11 not found: apt-get install pybind11-dev python3-dev)")
endif()
