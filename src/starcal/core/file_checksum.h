#pragma once
// Checksums of input files, for the provenance block of outputs and for cache keys: XXH3 64-bit
// (xxHash, Debian libxxhash-dev, seed 0) of a file's bytes, written "xxh3_64:<16 hex>". XXH3
// hashes at memory speed (~10+ GB/s a core), so checksumming costs about one read of the file.
#include <string>
#include <vector>

namespace starcal {

// "xxh3_64:<16 hex>" of the file's bytes, read in 1 MiB blocks. Throws InputError(path, reason)
// when the file cannot be opened or read.
std::string FileChecksum(const std::string& path);

// "xxh3_64:<16 hex>" of a byte string (cache keys and cache payload checks).
std::string BytesChecksum(const std::string& bytes);

// FileChecksum of every path, hashed on `num_threads` threads (0 = all cores); results in the
// order of `paths`. Throws the error of the first unreadable path (in input order), or with
// throw_on_error = false gives "" for each unreadable path.
std::vector<std::string> FileChecksums(const std::vector<std::string>& paths, int num_threads = 0,
                                       bool throw_on_error = true);

}  // namespace starcal
