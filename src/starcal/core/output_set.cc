#include "starcal/core/output_set.h"

#include <sys/stat.h>

#include <filesystem>
#include <mutex>
#include <set>
#include <vector>

namespace starcal {

namespace fs = std::filesystem;

namespace {

constexpr size_t kMaxRecordedFiles = 100000;  // an --out with more files is not an output folder
constexpr const char* kResumeCache = ".partial";

bool Stat(const std::string& path, uint64_t* inode, int64_t* mtime_ns, uint64_t* size) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) return false;
  *inode = static_cast<uint64_t>(st.st_ino);
  *mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
  *size = static_cast<uint64_t>(st.st_size);
  return true;
}

std::mutex g_written_mutex;
std::set<std::string> g_written;  // absolute, normalised paths

std::string Normalised(const std::string& path) {
  std::error_code ec;
  const fs::path absolute = fs::absolute(path, ec);
  return (ec ? fs::path(path) : absolute).lexically_normal().string();
}

bool WrittenByThisProcess(const std::string& path) {
  const std::string key = Normalised(path);
  std::lock_guard<std::mutex> lock(g_written_mutex);
  return g_written.count(key) > 0;
}

bool InResumeCache(const fs::path& relative) {
  return !relative.empty() && relative.begin()->string() == kResumeCache;
}

}  // namespace

void RecordWrittenFile(const std::string& path) {
  try {
    const std::string key = Normalised(path);
    std::lock_guard<std::mutex> lock(g_written_mutex);
    g_written.insert(key);
  } catch (...) {  // recording is best effort; it must never fail a write
  }
}

OutputSet::OutputSet(std::string path) : path_(std::move(path)) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path_, ec);
  existed_ = !ec && fs::exists(status);
  was_folder_ = existed_ && fs::is_directory(status);
  if (!existed_) return;
  if (!was_folder_) {
    FileState s;
    if (Stat(path_, &s.inode, &s.mtime_ns, &s.size)) before_[""] = s;
    return;
  }
  for (auto it = fs::recursive_directory_iterator(path_, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (before_.size() >= kMaxRecordedFiles) {
      snapshot_complete_ = false;
      return;
    }
    if (it->is_directory(ec)) {  // folders are recorded so that only new ones are removed
      before_[it->path().lexically_relative(path_).string() + "/"] = FileState{};
      continue;
    }
    FileState s;
    if (Stat(it->path().string(), &s.inode, &s.mtime_ns, &s.size))
      before_[it->path().lexically_relative(path_).string()] = s;
  }
  if (ec) snapshot_complete_ = false;
}

int OutputSet::Discard() const noexcept {
  try {
    if (!snapshot_complete_) return 0;  // cannot tell this command's files from others
    std::error_code ec;
    auto changed = [this](const std::string& full, const std::string& relative) {
      if (!WrittenByThisProcess(full)) return false;  // another process's file, or untouched
      const auto it = before_.find(relative);
      if (it == before_.end()) return true;
      FileState now;
      if (!Stat(full, &now.inode, &now.mtime_ns, &now.size)) return false;
      return now.inode != it->second.inode || now.mtime_ns != it->second.mtime_ns || now.size != it->second.size;
    };
    int removed = 0;
    const fs::file_status status = fs::symlink_status(path_, ec);
    if (ec || !fs::exists(status)) return 0;
    if (!fs::is_directory(status)) {  // an output file (map --out, export --out)
      if (!was_folder_ && changed(path_, "") && fs::remove(path_, ec)) ++removed;
      return removed;
    }
    if (existed_ && !was_folder_) return 0;
    std::vector<fs::path> to_remove, folders;
    for (auto it = fs::recursive_directory_iterator(path_, fs::directory_options::skip_permission_denied, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      const fs::path relative = it->path().lexically_relative(path_);
      if (InResumeCache(relative)) continue;
      if (it->is_directory(ec)) {
        if (!before_.count(relative.string() + "/")) folders.push_back(it->path());
        continue;
      }
      if (changed(it->path().string(), relative.string())) to_remove.push_back(it->path());
    }
    for (const auto& p : to_remove)
      if (fs::remove(p, ec)) ++removed;
    // Folders the command made and left empty (deepest first), then --out itself.
    for (auto it = folders.rbegin(); it != folders.rend(); ++it)
      if (fs::is_empty(*it, ec)) fs::remove(*it, ec);
    if (!existed_ && fs::is_empty(path_, ec)) fs::remove(path_, ec);
    return removed;
  } catch (...) {
    return 0;
  }
}

}  // namespace starcal
