starcal_module(core
  SOURCES rotation.cc csv.cc atomic_file.cc input_file.cc output_set.cc file_checksum.cc memory_info.cc
  DEPS Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json PkgConfig::XXHASH Threads::Threads)
