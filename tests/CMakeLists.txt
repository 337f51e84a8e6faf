# One subfolder per module; each adds its own starcal_test() executables.
file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_d ${_test_dirs})
  get_filename_component(_name ${_d} NAME)
  if(STARCAL_FLIGHT_ONLY AND NOT _name IN_LIST STARCAL_FLIGHT_MODULES)
    continue()  # the flight build: the tests of the flight-side modules only
  endif()
  if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
