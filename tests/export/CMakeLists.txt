starcal_test(test_export
  SOURCES polynomial2_test.cc opencv_export_test.cc fits_sip_test.cc c_header_test.cc
          export_cli_test.cc frame_attitude_test.cc
  DEPS starcal_export)
# The CLI test runs the starcal program and the C header test runs gcc.
if(TARGET starcal)
  add_dependencies(test_export starcal)
endif()
# The aarch64 run of the C header (skipped when absent): static, so qemu needs no arm64 libc.
find_program(STARCAL_AARCH64_GCC aarch64-linux-gnu-gcc)
find_program(STARCAL_QEMU_AARCH64 qemu-aarch64)
set(_aarch64_cc "")
set(_aarch64_run "")
if(STARCAL_AARCH64_GCC AND STARCAL_QEMU_AARCH64)
  set(_aarch64_cc "${STARCAL_AARCH64_GCC} -static")
  set(_aarch64_run "${STARCAL_QEMU_AARCH64}")
endif()
target_compile_definitions(test_export PRIVATE STARCAL_PROGRAM="$<TARGET_FILE:starcal>"
                                               STARCAL_C_COMPILER="${CMAKE_C_COMPILER}"
                                               STARCAL_AARCH64_C_COMPILER="${_aarch64_cc}"
                                               STARCAL_AARCH64_EMULATOR="${_aarch64_run}")
