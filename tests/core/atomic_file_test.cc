// AtomicFileWriter (core/atomic_file.h): a file streamed in pieces appears whole at Commit and
// never half-written; a writer destroyed uncommitted leaves nothing behind. CsvWriter::FlushTo
// streams a table into it with the same bytes as the table's text.
#include "starcal/core/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "starcal/core/csv.h"
#include "starcal/core/error.h"

namespace starcal {
namespace {

namespace fs = std::filesystem;

class AtomicFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("starcal_atomic_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int FilesIn() const { return static_cast<int>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator())); }
  fs::path dir_;
};

TEST_F(AtomicFile, PiecesAppearWholeAtCommitOnly) {
  const std::string path = (dir_ / "t.csv").string();
  AtomicFileWriter out(path);
  out.Write("a,b\n");
  out.Write("1,2\n");
  EXPECT_FALSE(fs::exists(path));  // only the temporary exists before Commit
  EXPECT_EQ(FilesIn(), 1);
  out.Commit();
  EXPECT_EQ(ReadFile(path), "a,b\n1,2\n");
  EXPECT_EQ(FilesIn(), 1);  // the temporary was renamed
  EXPECT_THROW(out.Write("x"), Error);
  EXPECT_THROW(out.Commit(), Error);
}

TEST_F(AtomicFile, UncommittedWriterLeavesNothingAndKeepsTheOldFile) {
  const std::string path = (dir_ / "t.csv").string();
  WriteFileAtomic(path, "old\n");
  {
    AtomicFileWriter out(path);
    out.Write("new, half written");
  }  // destroyed without Commit (an exception on the way)
  EXPECT_EQ(ReadFile(path), "old\n");
  EXPECT_EQ(FilesIn(), 1);
}

TEST_F(AtomicFile, AFolderThatIsNotThereIsNamedInTheError) {
  const std::string path = (dir_ / "missing" / "t.csv").string();
  try {
    AtomicFileWriter out(path);
    FAIL() << "opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot write: No such file or directory"), std::string::npos)
        << e.what();
  }
}

TEST_F(AtomicFile, CsvStreamedInPiecesEqualsTheWholeText) {
  CsvWriter whole({"i", "x"}), streamed({"i", "x"});
  const std::string path = (dir_ / "s.csv").string();
  AtomicFileWriter out(path);
  for (int i = 0; i < 5000; ++i) {
    for (CsvWriter* w : {&whole, &streamed}) {
      w->Add(i).Add(i * 0.1);
      w->EndRow();
    }
    if (i % 777 == 0) streamed.FlushTo(out);  // uneven pieces
  }
  streamed.FlushTo(out);
  EXPECT_TRUE(streamed.text().empty());
  out.Commit();
  EXPECT_EQ(ReadFile(path), whole.text());
}

}  // namespace
}  // namespace starcal
