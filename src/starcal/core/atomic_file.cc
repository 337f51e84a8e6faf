#include "starcal/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/core/input_file.h"
#include "starcal/core/output_set.h"

namespace starcal {

AtomicFileWriter::AtomicFileWriter(const std::string& path)
    : path_(path), tmp_(fmt::format("{}.tmp.{}", path, static_cast<long>(::getpid()))) {
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd_ < 0) throw Error(fmt::format("{}: cannot write: {}", path_, std::strerror(errno)));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void AtomicFileWriter::Fail(int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  throw Error(fmt::format("{}: cannot write: {}", path_, std::strerror(err)));
}

void AtomicFileWriter::Write(std::string_view bytes) {
  if (fd_ < 0) throw Error(path_ + ": cannot write: already committed or failed");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail(errno);
    }
    done += static_cast<size_t>(n);
  }
}

void AtomicFileWriter::Commit() {
  if (fd_ < 0) throw Error(path_ + ": cannot write: already committed or failed");
  if (::fsync(fd_) != 0) Fail(errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    throw Error(fmt::format("{}: cannot write: {}", path_, std::strerror(err)));
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    throw Error(fmt::format("{}: cannot write: {}", path_, std::strerror(err)));
  }
  RecordWrittenFile(path_);
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  AtomicFileWriter out(path);
  out.Write(content);
  out.Commit();
}

std::string ReadFile(const std::string& path) { return ReadFileUpTo(path, kMaxInputFileBytes); }

void MakeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw Error(fmt::format("{}: cannot create folder: {}", path, ec.message()));
}

}  // namespace starcal
