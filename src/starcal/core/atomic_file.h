#pragma once
// Atomic output: every file is written to a temporary name in the same folder and renamed,
// so a reader (or a killed run) never sees a half-written file.
#include <string>
#include <string_view>

namespace starcal {

// A file written atomically in pieces (a large table streamed out instead of built in memory):
// to a temporary name in the same folder, fsynced and renamed by Commit; removed when destroyed
// uncommitted (an exception on the way). Errors as WriteFileAtomic.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  // Appends bytes; throws Error naming the path (e.g. "No space left on device").
  void Write(std::string_view bytes);
  // fsync + rename to the path; the file then counts as written (output_set.h).
  void Commit();

 private:
  [[noreturn]] void Fail(int err);
  std::string path_, tmp_;
  int fd_ = -1;
};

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
