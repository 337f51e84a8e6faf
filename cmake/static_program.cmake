# The starcal program links CFITSIO and the sparse and dense algebra under Ceres (SuiteSparse,
# CXSparse, LAPACK, BLAS, ATLAS) from Debian's static archives, so that a `starcal` process
# maps 24 shared libraries instead of 67 (start-up ~22 -> ~9 ms; docs/performance.md,
# "Session 9"). Only a target whose property STARCAL_STATIC_DEPS is ON gets the archives
# (starcal_link_static_deps): the Python module, the tests and a project linking the installed
# package keep the shared libraries (the genexes below are evaluated for the target being linked,
# and the imported targets changed here are found anew by such a project). CFITSIO's archive
# needs libcurl for its network drivers, which starcal never opens (fits_open_diskfile):
# tools/starcal/cfitsio_local_files.c answers those calls with failure instead of loading
# libcurl-gnutls and its 30 libraries. When an archive is missing, everything stays shared.
option(STARCAL_STATIC_PROGRAM "Link the starcal program against the static archives of CFITSIO and of Ceres' algebra" ON)

set(_starcal_static_ok OFF)
if(STARCAL_STATIC_PROGRAM AND NOT STARCAL_SANITIZE AND TARGET Ceres::ceres AND TARGET PkgConfig::CFITSIO)
  set(_starcal_static_ok ON)
  set(_starcal_archives)
  # name of the archive -> found path (one variable each, STARCAL_ARCHIVE_<name>)
  foreach(_name cfitsio bz2 spqr cholmod amd camd colamd ccolamd suitesparseconfig cxsparse lapack f77blas blas atlas gfortran quadmath gomp)
    find_library(STARCAL_ARCHIVE_${_name} NAMES lib${_name}.a
                 HINTS ${CMAKE_CXX_IMPLICIT_LINK_DIRECTORIES} PATH_SUFFIXES atlas)
    if(NOT STARCAL_ARCHIVE_${_name})
      message(STATUS "starcal: lib${_name}.a not found: the starcal program links the shared libraries")
      set(_starcal_static_ok OFF)
      break()
    endif()
  endforeach()
  # Debian ships no libmetis.a: CHOLMOD's partitioner stays shared (libmetis5, without its -dev).
  find_library(STARCAL_METIS NAMES metis libmetis.so.5)
  if(_starcal_static_ok AND NOT STARCAL_METIS)
    message(STATUS "starcal: libmetis not found: the starcal program links the shared libraries")
    set(_starcal_static_ok OFF)
  endif()
endif()

if(_starcal_static_ok)
  set(_static "$<BOOL:$<TARGET_PROPERTY:STARCAL_STATIC_DEPS>>")
  add_library(starcal_cfitsio_local_files STATIC ${PROJECT_SOURCE_DIR}/tools/starcal/cfitsio_local_files.c)
  get_target_property(_cfitsio_shared PkgConfig::CFITSIO INTERFACE_LINK_LIBRARIES)
  set(_cfitsio_static ${STARCAL_ARCHIVE_cfitsio} starcal_cfitsio_local_files ${STARCAL_ARCHIVE_bz2} ZLIB::ZLIB Threads::Threads m)
  set_property(TARGET PkgConfig::CFITSIO PROPERTY INTERFACE_LINK_LIBRARIES
               "$<IF:${_static},${_cfitsio_static},${_cfitsio_shared}>")
  # Ceres itself is an archive already; its interface lists glog, gflags, threads, Eigen and the
  # algebra. The algebra is replaced by its archives (ATLAS's LAPACK and BLAS, as the shared
  # alternatives on Debian), in link order; glog and gflags stay shared.
  get_target_property(_ceres_shared Ceres::ceres INTERFACE_LINK_LIBRARIES)
  set(_ceres_static Threads::Threads glog::glog gflags Eigen3::Eigen)
  foreach(_name spqr cholmod amd camd colamd ccolamd suitesparseconfig cxsparse lapack f77blas blas atlas)
    list(APPEND _ceres_static ${STARCAL_ARCHIVE_${_name}})
  endforeach()
  list(APPEND _ceres_static ${STARCAL_METIS} ${STARCAL_ARCHIVE_gfortran} ${STARCAL_ARCHIVE_quadmath} ${STARCAL_ARCHIVE_gomp} rt m)
  set_property(TARGET Ceres::ceres PROPERTY INTERFACE_LINK_LIBRARIES
               "$<IF:${_static},${_ceres_static},${_ceres_shared}>")
  message(STATUS "starcal: the starcal program links CFITSIO and Ceres' algebra statically")
endif()

# Links `target` (an executable) with the archives above, when they were found.
function(starcal_link_static_deps target)
  if(_starcal_static_ok)
    set_property(TARGET ${target} PROPERTY STARCAL_STATIC_DEPS ON)
  endif()
endfunction()
