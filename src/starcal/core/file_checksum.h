#pragma once
// Checksums of input files, for the provenance block of outputs and for cache keys: XXH3 64-bit
// (xxHash, Debian libxxhash-dev, seed 0) of a file's bytes, written "xxh3_64:<16 hex>". XXH3
// hashes at memory speed (~10+ GB/s a core), so checksumming costs about one read of the file.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace starcal {

// "xxh3_64:<16 hex>" of the file's bytes, read in 1 MiB blocks; a checksum remembered by a
// ReadChecksum of the same unchanged file is returned without reading it. Throws
// InputError(path, reason) when the file cannot be opened or read.
std::string FileChecksum(const std::string& path);

// Whether readers that read a whole file (image::ReadFits) hash it as they read and remember the
// checksum for FileChecksum (off by default: the hash costs ~2 ms per 40 MB, worth it only when
// the checksums are wanted, as in the CLI's provenance). Process-wide; thread-safe.
void SetRememberReadChecksums(bool on);
bool RememberReadChecksums();

// The checksum a ReadChecksum remembered for `path`, if any and the file is unchanged since.
std::optional<std::string> RememberedFileChecksum(const std::string& path);

// The checksum of a file computed while a reader reads it through its descriptor, every byte
// once and in order. Finish() remembers it for FileChecksum when every byte was hashed, the file
// (device, inode, size, modification and change times) did not change while it was read and it
// was last modified at least 0.1 s before (3 s on a file system of whole-second times: a newer
// file could change within one tick of the file system's clock without its times changing).
// Remembered values are used while those stay the same.
// Does nothing unless RememberReadChecksums() is on.
class ReadChecksum {
 public:
  // `fd`: the reader's open descriptor of `path` (fstat'ed now and at Finish).
  ReadChecksum(const std::string& path, int fd);
  ~ReadChecksum();
  ReadChecksum(const ReadChecksum&) = delete;
  ReadChecksum& operator=(const ReadChecksum&) = delete;
  // True when the bytes are to be hashed (remembering on and the file could be fstat'ed).
  bool active() const { return state_ != nullptr; }
  // Hashes the next `bytes` bytes of the file.
  void Update(const void* data, size_t bytes);
  // Remembers the checksum if the whole unchanged file was hashed; returns whether it did.
  bool Finish();

 private:
  int fd_ = -1;
  void* state_ = nullptr;  // XXH3_state_t
  uint64_t hashed_bytes_ = 0;
  struct Identity {
    uint64_t device = 0, inode = 0, size = 0;
    int64_t mtime_ns = 0, ctime_ns = 0;
    bool operator==(const Identity& o) const {
      return device == o.device && inode == o.inode && size == o.size && mtime_ns == o.mtime_ns && ctime_ns == o.ctime_ns;
    }
  } identity_;
  friend struct ReadChecksumMemo;
};

// "xxh3_64:<16 hex>" of a byte string (cache keys and cache payload checks).
std::string BytesChecksum(const std::string& bytes);

// FileChecksum of every path, hashed on `num_threads` threads (0 = all cores); results in the
// order of `paths`. Throws the error of the first unreadable path (in input order), or with
// throw_on_error = false gives "" for each unreadable path.
std::vector<std::string> FileChecksums(const std::vector<std::string>& paths, int num_threads = 0,
                                       bool throw_on_error = true);

}  // namespace starcal
