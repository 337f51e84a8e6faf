// File checksums: XXH3-64 reference values, files larger than the read block, the parallel
// version against the serial one, and errors naming the file.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <ctime>

#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"

namespace starcal {
namespace {

std::string Scratch(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("starcal_checksum_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(FileChecksum, EmptyFileGivesTheXxh3ReferenceValue) {
  // XXH3_64bits of no bytes, seed 0: 0x2D06800538D394C2 (xxHash's published sanity value).
  const std::string path = Scratch("empty");
  WriteBytes(path, "");
  EXPECT_EQ(FileChecksum(path), "xxh3_64:2d06800538d394c2");
}

TEST(FileChecksum, BlockBoundariesDoNotChangeTheHashAndParallelEqualsSerial) {
  std::mt19937_64 rng(5);
  std::vector<std::string> paths;
  // Sizes around the 1 MiB read block and the XXH3 stripe and block sizes.
  for (size_t size : {size_t{1}, size_t{240}, size_t{241}, size_t{1} << 20, (size_t{1} << 20) + 1, size_t{3} << 20}) {
    std::string bytes(size, '\0');
    for (auto& c : bytes) c = static_cast<char>(rng());
    paths.push_back(Scratch("f" + std::to_string(size)));
    WriteBytes(paths.back(), bytes);
    // One bit flipped anywhere changes the hash.
    std::string flipped = bytes;
    flipped[size / 2] ^= 1;
    WriteBytes(paths.back() + ".flipped", flipped);
    EXPECT_NE(FileChecksum(paths.back()), FileChecksum(paths.back() + ".flipped")) << size;
  }
  std::vector<std::string> serial;
  for (const auto& p : paths) serial.push_back(FileChecksum(p));
  EXPECT_EQ(FileChecksums(paths, 3), serial);
  EXPECT_EQ(FileChecksums(paths, 1), serial);
}

TEST(FileChecksum, UnreadableFileIsAnInputErrorNamingIt) {
  const std::string missing = Scratch("missing.csv");
  try {
    FileChecksum(missing);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string present = Scratch("present");
  WriteBytes(present, "x");
  EXPECT_THROW(FileChecksums({present, missing}), InputError);
  const auto sums = FileChecksums({present, missing}, 2, /*throw_on_error=*/false);
  EXPECT_EQ(sums[0], FileChecksum(present));
  EXPECT_EQ(sums[1], "");
}

}  // namespace
}  // namespace starcal

namespace starcal {
namespace {

// Sets the modification time of `path` to `seconds` ago (negative: in the future).
void SetAgeSeconds(const std::string& path, int seconds) {
  struct timespec times[2];
  ::clock_gettime(CLOCK_REALTIME, &times[0]);
  times[0].tv_sec -= seconds;
  times[1] = times[0];
  ASSERT_EQ(::utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
}

// Reads `path` whole through ReadChecksum in pieces of `piece` bytes (or `stop_after` bytes only).
bool HashWhileReading(const std::string& path, size_t piece, size_t stop_after = SIZE_MAX) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  EXPECT_GE(fd, 0);
  ReadChecksum checksum(path, fd);
  std::vector<char> buf(piece);
  size_t total = 0;
  for (ssize_t n; total < stop_after && (n = ::read(fd, buf.data(), std::min(piece, stop_after - total))) > 0;) {
    checksum.Update(buf.data(), static_cast<size_t>(n));
    total += static_cast<size_t>(n);
  }
  const bool remembered = checksum.Finish();
  ::close(fd);
  return remembered;
}

// A checksum computed while a reader reads the file equals the one of its bytes, is remembered
// only for a file read whole and unchanged, and only when remembering is on.
TEST(ReadChecksum, RememberedOnlyForTheWholeUnchangedFile) {
  std::mt19937_64 rng(11);
  std::string bytes((size_t{1} << 20) + 333, '\0');
  for (auto& c : bytes) c = static_cast<char>(rng());
  const std::string path = Scratch("read_checksum");
  WriteBytes(path, bytes);
  const std::string expected = BytesChecksum(bytes);
  SetRememberReadChecksums(true);
  // Modified "now" (in the future here, so that no delay of this test can make it old): a later
  // write in the same clock tick could go unseen, so it is not remembered.
  SetAgeSeconds(path, -3600);
  EXPECT_FALSE(HashWhileReading(path, 4096));
  EXPECT_FALSE(RememberedFileChecksum(path).has_value());
  SetAgeSeconds(path, 3600);
  SetRememberReadChecksums(false);
  EXPECT_FALSE(HashWhileReading(path, 4096));
  EXPECT_FALSE(RememberedFileChecksum(path).has_value());
  SetRememberReadChecksums(true);
  EXPECT_FALSE(HashWhileReading(path, 4096, bytes.size() - 1));  // one byte short
  EXPECT_FALSE(RememberedFileChecksum(path).has_value());
  EXPECT_TRUE(HashWhileReading(path, 77777));
  ASSERT_TRUE(RememberedFileChecksum(path).has_value());
  EXPECT_EQ(*RememberedFileChecksum(path), expected);
  EXPECT_EQ(FileChecksum(path), expected);
  // Rewritten in place (same inode and size, new bytes): the remembered value is not used.
  bytes[5] ^= 1;
  WriteBytes(path, bytes);
  EXPECT_FALSE(RememberedFileChecksum(path).has_value());
  EXPECT_EQ(FileChecksum(path), BytesChecksum(bytes));
  SetRememberReadChecksums(false);
}

}  // namespace
}  // namespace starcal
