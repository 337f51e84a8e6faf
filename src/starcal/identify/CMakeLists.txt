# Star identification. Lost-in-space (pattern database + identifier): _identify_lis_sources.
# Guided matching (needs the camera model): _identify_guided_sources. attitude_solver.cc is the
# per-frame attitude fit of all of them and of calibrate.
set(_identify_lis_sources
  attitude_solver.cc
  pattern_geometry.cc
  pattern_database.cc
  pattern_database_io.cc
  lis_verify.cc
  lost_in_space.cc
  pattern_candidates.cc
  pattern_bands.cc
)
set(_identify_guided_sources
  guided_match.cc
  guided_verify.cc
)

starcal_module(identify
  SOURCES ${_identify_lis_sources} ${_identify_guided_sources}
  DEPS starcal_core starcal_catalog starcal_camera Eigen3::Eigen fmt::fmt)
