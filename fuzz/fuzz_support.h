#pragma once
// Helpers shared by the libFuzzer targets: the readers under test take file paths, so each
// input is written to a per-process scratch file first (tmpfs /dev/shm when present).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace starcal::fuzz {

// Path of this process's scratch file with the given suffix (one per target and process).
inline std::string ScratchPath(const std::string& suffix) {
  const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  return std::string(dir) + "/starcal_fuzz_" + std::to_string(getpid()) + suffix;
}

// Writes the fuzzer input to `path` (overwriting). Returns false when it cannot be written.
inline bool WriteInput(const std::string& path, const uint8_t* data, size_t size) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return false;
  const size_t written = size == 0 ? 0 : std::fwrite(data, 1, size, file);
  std::fclose(file);
  return written == size;
}

// Keys the seed writer (make_seeds.cc) and the cache targets share: the resume-cache key and
// the content of the frame's input file whose checksum a cache entry must carry
// (fuzz_resume_cache), and the catalogue-cache key (fuzz_catalog_cache).
inline constexpr char kResumeKey[] = "fnv1a64:0123456789abcdef";
inline constexpr char kResumeFrameInput[] = "x_px,y_px,flux\n10.5,20.25,1500\n";
inline constexpr char kCatalogCacheKey[] = "fuzzkey0123456789";

}  // namespace starcal::fuzz
