starcal_test(test_core SOURCES rotation_test.cc csv_test.cc file_checksum_test.cc atomic_file_test.cc DEPS starcal_core)
