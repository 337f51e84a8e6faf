starcal_module(image
  SOURCES colour.cc image.cc read_image.cc fits_io.cc tiff_reader.cc png_reader.cc jpeg_reader.cc render.cc pixel_mask.cc fixed_pattern.cc
  DEPS starcal_core PkgConfig::CFITSIO TIFF::TIFF PNG::PNG JPEG::JPEG)
target_compile_options(starcal_image PRIVATE -O3)
