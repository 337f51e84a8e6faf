#include "starcal/core/file_checksum.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>
#if defined(__x86_64__)
// Debian's x86-64 libxxhash chooses SSE2, AVX2 or AVX-512 at run time in its *_dispatch entry
// points (the same hash); this header makes XXH3_64bits* below call them.
#include <xxh_x86dispatch.h>
#endif

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <ctime>
#include <utility>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/core/input_file.h"

namespace starcal {

namespace {
std::string ChecksumText(XXH64_hash_t h) {
  return fmt::format("xxh3_64:{:016x}", static_cast<unsigned long long>(h));
}
std::atomic<bool> g_remember_read_checksums{false};
}  // namespace

// The checksums remembered by ReadChecksum::Finish, by (device, inode); at most kMaxEntries
// (then it starts again empty: a series of more frames re-reads the older ones for its checksums).
struct ReadChecksumMemo {
  using Identity = ReadChecksum::Identity;
  static constexpr size_t kMaxEntries = 1 << 16;
  std::mutex mutex;
  std::map<std::pair<uint64_t, uint64_t>, std::pair<Identity, std::string>> entries;

  static ReadChecksumMemo& Get() {
    static ReadChecksumMemo memo;
    return memo;
  }
  static std::optional<Identity> IdentityOf(const struct stat& st) {
    if (!S_ISREG(st.st_mode)) return std::nullopt;
    Identity id;
    id.device = static_cast<uint64_t>(st.st_dev);
    id.inode = static_cast<uint64_t>(st.st_ino);
    id.size = static_cast<uint64_t>(st.st_size);
    id.mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
    id.ctime_ns = static_cast<int64_t>(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec;
    return id;
  }
  void Remember(const Identity& id, std::string checksum) {
    std::lock_guard<std::mutex> lock(mutex);
    if (entries.size() >= kMaxEntries) entries.clear();
    entries[{id.device, id.inode}] = {id, std::move(checksum)};
  }
  std::optional<std::string> Find(const std::string& path) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (entries.empty()) return std::nullopt;
    }
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return std::nullopt;
    const std::optional<Identity> id = IdentityOf(st);
    if (!id) return std::nullopt;
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = entries.find({id->device, id->inode});
    if (it == entries.end() || !(it->second.first == *id)) return std::nullopt;
    return it->second.second;
  }
};

void SetRememberReadChecksums(bool on) { g_remember_read_checksums = on; }
bool RememberReadChecksums() { return g_remember_read_checksums; }
std::optional<std::string> RememberedFileChecksum(const std::string& path) { return ReadChecksumMemo::Get().Find(path); }

ReadChecksum::ReadChecksum(const std::string& path, int fd) : fd_(fd) {
  if (!RememberReadChecksums()) return;
  struct stat st {};
  if (::fstat(fd, &st) != 0) return;
  const std::optional<Identity> id = ReadChecksumMemo::IdentityOf(st);
  if (!id) return;
  XXH3_state_t* state = XXH3_createState();
  if (state == nullptr || XXH3_64bits_reset(state) != XXH_OK) {
    XXH3_freeState(state);
    return;
  }
  identity_ = *id;
  state_ = state;
}

ReadChecksum::~ReadChecksum() { XXH3_freeState(static_cast<XXH3_state_t*>(state_)); }

void ReadChecksum::Update(const void* data, size_t bytes) {
  if (state_ == nullptr) return;
  XXH3_64bits_update(static_cast<XXH3_state_t*>(state_), data, bytes);
  hashed_bytes_ += bytes;
}

bool ReadChecksum::Finish() {
  if (state_ == nullptr || hashed_bytes_ != identity_.size) return false;
  struct stat st {};
  if (::fstat(fd_, &st) != 0) return false;
  const std::optional<Identity> now = ReadChecksumMemo::IdentityOf(st);
  if (!now || !(*now == identity_)) return false;
  // A file modified very recently is not remembered: a later write within the same tick of the
  // file system's clock could leave its modification time as it is. Older, any write changes it.
  // The tick: the kernel's coarse clock (<= 10 ms) on file systems with sub-second times; 1-2 s
  // where times are whole seconds (FAT, ext3), told apart by the time's fraction of a second.
  const int64_t racy_ns = identity_.mtime_ns % 1000000000 != 0 ? 100000000 : 3000000000;
  struct timespec clock {};
  if (::clock_gettime(CLOCK_REALTIME, &clock) != 0) return false;
  const int64_t now_ns = static_cast<int64_t>(clock.tv_sec) * 1000000000 + clock.tv_nsec;
  if (identity_.mtime_ns > now_ns - racy_ns) return false;
  ReadChecksumMemo::Get().Remember(identity_, ChecksumText(XXH3_64bits_digest(static_cast<XXH3_state_t*>(state_))));
  return true;
}

std::string BytesChecksum(const std::string& bytes) {
  return ChecksumText(XXH3_64bits(bytes.data(), bytes.size()));
}

std::string FileChecksum(const std::string& path) {
  const uint64_t size = CheckInputFile(path);  // regular files only: a FIFO or /dev/zero would never end
  if (std::optional<std::string> remembered = RememberedFileChecksum(path)) return *remembered;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, std::string("cannot open file: ") + std::strerror(errno));
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
  XXH3_state_t* state = XXH3_createState();
  if (!state || XXH3_64bits_reset(state) != XXH_OK) {
    XXH3_freeState(state);
    ::close(fd);
    throw Error(path + ": cannot allocate the checksum state");
  }
  // 1 MiB reads: large enough that the copy from the page cache, not the system calls, sets the pace.
  // The buffer is not zero-filled and no larger than the file (+1 to see its end in one read): a
  // small file (a manifest) costs no page faults for a mebibyte it never uses.
  const size_t buf_size = static_cast<size_t>(std::min<uint64_t>(size + 1, 1 << 20));
  std::unique_ptr<char[]> buf(new char[buf_size]);
  for (;;) {
    const ssize_t n = ::read(fd, buf.get(), buf_size);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      XXH3_freeState(state);
      ::close(fd);
      throw InputError(path, std::string("cannot read file: ") + std::strerror(err));
    }
    XXH3_64bits_update(state, buf.get(), static_cast<size_t>(n));
  }
  const XXH64_hash_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  ::close(fd);
  return ChecksumText(h);
}

std::vector<std::string> FileChecksums(const std::vector<std::string>& paths, int num_threads, bool throw_on_error) {
  const int n = static_cast<int>(paths.size());
  int threads = num_threads > 0 ? num_threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, n));
  std::vector<std::string> sums(paths.size());
  std::vector<std::exception_ptr> errors(paths.size());
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        sums[i] = FileChecksum(paths[i]);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (throw_on_error)
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);  // the first failing path in input order
  return sums;
}

}  // namespace starcal
