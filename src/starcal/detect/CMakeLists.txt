starcal_module(detect
  SOURCES detect_options.cc background.cc classify.cc clipped_noise.cc outliers.cc gain_estimate.cc masked_pixels.cc hot_pixel_map.cc segment.cc centroid.cc peaks.cc detect.cc
  DEPS starcal_image starcal_core Eigen3::Eigen)
# -fopenmp-simd: `#pragma omp simd` reductions in the PSF fit (no OpenMP runtime is used).
target_compile_options(starcal_detect PRIVATE -O3 -fopenmp-simd)
