#pragma once
// Atomic output: every file is written to a temporary name in the same folder and renamed,
// so a reader (or a killed run) never sees a half-written file.
#include <string>

namespace starcal {

// Writes `content` to `path` atomically (temp file + fsync + rename). Throws Error with the
// path and the system's reason (e.g. "No space left on device") on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

// Reads a whole file; throws InputError(path, reason) when it cannot be read.
std::string ReadFile(const std::string& path);

// Creates a folder and its parents if needed; throws Error on failure.
void MakeDirectories(const std::string& path);

// "xxh3_64:<hex>" of a file's bytes (provenance, cache keys); core/file_checksum.h.
std::string FileChecksum(const std::string& path);

}  // namespace starcal
