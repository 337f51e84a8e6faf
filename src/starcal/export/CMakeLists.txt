starcal_module(export
  SOURCES polynomial2.cc opencv_export.cc fits_sip_export.cc c_header_export.cc
          temperature_table.cc frame_attitude.cc
  DEPS starcal_analysis starcal_calibration starcal_camera starcal_core fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE_DEPS Ceres::ceres)
