starcal_module(pipeline
  SOURCES identify_frames.cc pattern_databases.cc detect_frames.cc series_detection.cc fixed_pattern_series.cc memory_estimate.cc holdout.cc parity.cc resume.cc run.cc shard.cc truth_check.cc
  DEPS starcal_analysis starcal_calibrate starcal_sim starcal_series starcal_identify starcal_detect starcal_image starcal_catalog
       starcal_astrometry starcal_camera starcal_core Threads::Threads fmt::fmt)
