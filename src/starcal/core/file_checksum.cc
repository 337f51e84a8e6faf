#include "starcal/core/file_checksum.h"

#include <fcntl.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <exception>
#include <thread>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/core/input_file.h"

namespace starcal {

std::string BytesChecksum(const std::string& bytes) {
  return fmt::format("xxh3_64:{:016x}",
                     static_cast<unsigned long long>(XXH3_64bits(bytes.data(), bytes.size())));
}

std::string FileChecksum(const std::string& path) {
  CheckInputFile(path);  // regular files only: a FIFO or /dev/zero would never end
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
  std::vector<char> buf(1 << 20);
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      XXH3_freeState(state);
      ::close(fd);
      throw InputError(path, std::string("cannot read file: ") + std::strerror(err));
    }
    XXH3_64bits_update(state, buf.data(), static_cast<size_t>(n));
  }
  const XXH64_hash_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  ::close(fd);
  return fmt::format("xxh3_64:{:016x}", static_cast<unsigned long long>(h));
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
