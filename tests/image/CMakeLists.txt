starcal_test(test_image
  SOURCES colour_test.cc fixed_pattern_test.cc image_io_test.cc image_view_test.cc render_test.cc write_helpers.cc
  DEPS starcal_image PkgConfig::CFITSIO TIFF::TIFF PNG::PNG JPEG::JPEG)
