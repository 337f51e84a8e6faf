#pragma once
// Internal to the detect module: function multi-versioning on x86 only.
// STARCAL_TARGET_CLONES("avx2", "default") before a function compiles it once per instruction
// set (GCC's target_clones; the loader picks the best the CPU has). On other processors
// (aarch64: the flight computers) it is empty and the function is compiled once, for the
// baseline (NEON on aarch64). The functions it marks are plain C++ loops: every version
// computes the same thing; see docs/detection.md for where the versions round differently.
#if defined(__x86_64__) || defined(__i386__)
#define STARCAL_TARGET_CLONES(...) __attribute__((target_clones(__VA_ARGS__)))
#else
#define STARCAL_TARGET_CLONES(...)
#endif
