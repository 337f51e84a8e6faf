#pragma once
// The outputs of one command as a set: what a command wrote is removed again when it fails,
// so a failed command leaves its --out as it found it (SPEC section 6: "where the whole
// command cannot succeed, nothing is left in --out").
#include <cstdint>
#include <map>
#include <string>

namespace starcal {

// Records that this process wrote the file `path` (WriteFileAtomic and the FITS writer call it;
// thread-safe), so that OutputSet::Discard removes only files this process wrote.
void RecordWrittenFile(const std::string& path);

// Snapshot of an output path (a folder, or one output file) taken before a command runs.
// Discard() removes every file that this process wrote there since (RecordWrittenFile; a
// replaced file is gone: its earlier content cannot be brought back), except the resume cache `.partial/` of
// `starcal run` (pipeline/resume.h), and the folder itself when the command created it and
// nothing else is left in it. Files the command did not touch stay.
class OutputSet {
 public:
  // Records the state of `path` (nothing when it does not exist yet).
  explicit OutputSet(std::string path);

  // Removes what was written since the snapshot; never throws. Returns the number of files removed.
  int Discard() const noexcept;

 private:
  struct FileState {
    uint64_t inode = 0;
    int64_t mtime_ns = 0;
    uint64_t size = 0;
  };
  std::string path_;
  bool existed_ = false;
  bool was_folder_ = false;
  bool snapshot_complete_ = true;  // false when the folder held too many files to record
  std::map<std::string, FileState> before_;  // relative path -> state
};

}  // namespace starcal
