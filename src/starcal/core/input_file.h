#pragma once
// Input files are checked before they are opened: only regular files of a bounded size are
// read, so no input (a FIFO, /dev/zero, a folder, a symlink loop, a huge file) can block a
// command, make it read forever or allocate without bound (docs/robustness.md).
#include <cstddef>
#include <cstdint>
#include <string>

namespace starcal {

// Largest file read whole into memory (manifest, calibration JSON, CSV tables, catalogue and
// image files, and a gzipped catalogue once inflated): 1 GiB. Checked against the file's size
// before anything is allocated, and again while reading.
inline constexpr size_t kMaxInputFileBytes = size_t{1} << 30;

// Throws InputError(path, problem) unless `path` names a regular file (symlinks followed):
// "does not exist", "broken symlink ...", "symlink loop ...", "is a folder, not a file",
// "is a FIFO, not a regular file", "is a socket, ...", "is a device, ...". Returns its size in
// bytes. Every reader calls it (through ReadFile or directly) before opening a file.
uint64_t CheckInputFile(const std::string& path);

// Reads a whole regular file (CheckInputFile) of at most `max_bytes`; throws
// InputError(path, "... is more than the ... an input file may have") when it is larger.
// ReadFile (atomic_file.h) is ReadFileUpTo(path, kMaxInputFileBytes).
std::string ReadFileUpTo(const std::string& path, size_t max_bytes);

// "1 GiB", "200 MiB", "1.5 MiB", "512 bytes": a byte count for messages.
std::string ByteCountText(uint64_t bytes);

}  // namespace starcal
