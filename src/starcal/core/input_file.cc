#include "starcal/core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "starcal/core/error.h"

namespace starcal {

uint64_t CheckInputFile(const std::string& path) {
  if (path.empty()) throw InputError("(empty path)", "no file named");
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ELOOP) throw InputError(path, "symlink loop (too many levels of symbolic links)");
    if (err == ENOENT) {
      struct stat link;
      if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode))
        throw InputError(path, "broken symlink (its target does not exist)");
      throw InputError(path, "does not exist");
    }
    if (err == ENOTDIR) throw InputError(path, "does not exist (a part of the path is not a folder)");
    throw InputError(path, std::string("cannot open file: ") + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a folder, not a file");
  if (S_ISFIFO(st.st_mode)) throw InputError(path, "is a FIFO, not a regular file");
  if (S_ISSOCK(st.st_mode)) throw InputError(path, "is a socket, not a regular file");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) throw InputError(path, "is a device, not a regular file");
  if (!S_ISREG(st.st_mode)) throw InputError(path, "is not a regular file");
  return static_cast<uint64_t>(st.st_size);
}

std::string ByteCountText(uint64_t bytes) {
  if (bytes >= (uint64_t{1} << 30) && bytes % (uint64_t{1} << 30) == 0) return fmt::format("{} GiB", bytes >> 30);
  if (bytes >= (uint64_t{1} << 20) && bytes % (uint64_t{1} << 20) == 0) return fmt::format("{} MiB", bytes >> 20);
  if (bytes >= (uint64_t{1} << 20)) return fmt::format("{:.1f} MiB", bytes / 1048576.0);
  return fmt::format("{} bytes", bytes);
}

std::string ReadFileUpTo(const std::string& path, size_t max_bytes) {
  const uint64_t size = CheckInputFile(path);
  auto too_large = [&](uint64_t have) {
    return InputError(path, fmt::format("{} is more than the {} an input file may have", ByteCountText(have),
                                        ByteCountText(max_bytes)));
  };
  if (size > max_bytes) throw too_large(size);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, std::string("cannot open file: ") + std::strerror(errno));
  std::string out;
  out.reserve(static_cast<size_t>(size));
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw InputError(path, std::string("cannot read file: ") + std::strerror(err));
    }
    if (n == 0) break;
    if (out.size() + static_cast<size_t>(n) > max_bytes) {  // the file grew while being read
      ::close(fd);
      throw too_large(out.size() + static_cast<size_t>(n));
    }
    out.append(buffer, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

}  // namespace starcal
