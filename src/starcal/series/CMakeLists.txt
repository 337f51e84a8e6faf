starcal_module(series
  SOURCES manifest.cc manifest_keys.cc detections_csv.cc
  DEPS starcal_image starcal_astrometry starcal_core nlohmann_json::nlohmann_json fmt::fmt)
