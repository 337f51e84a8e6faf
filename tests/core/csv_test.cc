#include "starcal/core/csv.h"

#include <gtest/gtest.h>

#include <fstream>
#include <utility>
#include <vector>

#include "starcal/core/error.h"

namespace starcal {
namespace {

TEST(Csv, ParsesHeaderCommentsAndNumbers) {
  const auto t = CsvTable::Parse("# c\nx_px,y_px,flux\n1.5, 2,3e2\n\n4,5,6\n", "a.csv");
  ASSERT_EQ(t.num_rows(), 2u);
  EXPECT_DOUBLE_EQ(t.Number(0, t.Column("flux")), 300.0);
  EXPECT_DOUBLE_EQ(t.Number(1, t.Column("x_px")), 4.0);
  EXPECT_EQ(t.LineOf(1), 5u);
}

TEST(Csv, ErrorsNameFileAndLine) {
  try {
    const auto t = CsvTable::Parse("x_px,y_px\n1,abc\n", "f.csv");
    t.Number(0, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("f.csv:2:", 0), 0u) << e.what();
  }
  EXPECT_THROW(CsvTable::Parse("x,y\n1,2,3\n", "g.csv"), InputError);
  EXPECT_THROW(CsvTable::Parse("", "h.csv"), InputError);
  EXPECT_THROW(CsvTable::Parse("x\nnan\n", "i.csv").Number(0, 0), InputError);
  EXPECT_THROW(CsvTable::Parse("x\n1\n", "j.csv").Column("y"), InputError);
}

TEST(Csv, ReadInPiecesGivesReadsRowsAndLinesPieceByPiece) {
  const std::string path = ::testing::TempDir() + "/pieces.csv";
  const std::string text = "\xEF\xBB\xBF# comment\nx,y\n1,2\n\n3,4\n5,6\r\n# c\n7,8\n9,10\n";
  {
    std::ofstream out(path, std::ios::binary);
    out << text;
  }
  const CsvTable whole = CsvTable::Read(path);
  ASSERT_EQ(whole.num_rows(), 5u);
  std::vector<size_t> piece_rows;
  std::vector<std::pair<double, size_t>> rows;  // (x, line)
  CsvTable::ReadInPieces(path, 2, [&](const CsvTable& t) {
    piece_rows.push_back(t.num_rows());
    EXPECT_EQ(t.header(), whole.header());
    for (size_t r = 0; r < t.num_rows(); ++r) rows.emplace_back(t.Number(r, t.Column("x")), t.LineOf(r));
  });
  EXPECT_EQ(piece_rows, (std::vector<size_t>{2, 2, 1}));
  ASSERT_EQ(rows.size(), 5u);
  for (size_t r = 0; r < 5; ++r) {
    EXPECT_EQ(rows[r].first, whole.Number(r, 0));
    EXPECT_EQ(rows[r].second, whole.LineOf(r));
  }
  EXPECT_EQ(rows[4].second, 9u);
  // A malformed row names its line; an empty file and a missing one are refused.
  {
    std::ofstream out(path, std::ios::binary);
    out << "x,y\n1,2\n3,4\n5\n";
  }
  try {
    CsvTable::ReadInPieces(path, 1, [](const CsvTable&) {});
    FAIL() << "not refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pieces.csv:4: 1 fields where the header has 2"), std::string::npos) << e.what();
  }
  { std::ofstream out(path, std::ios::binary); }
  EXPECT_THROW(CsvTable::ReadInPieces(path, 1, [](const CsvTable&) {}), InputError);
  EXPECT_THROW(CsvTable::ReadInPieces(path + ".none", 1, [](const CsvTable&) {}), InputError);
}

TEST(Csv, WriterRoundTripsNumbers) {
  CsvWriter w({"a", "b"});
  w.Add(0.1234567890123).Add(std::string("s,t"));
  w.EndRow();
  const auto t = CsvTable::Parse(w.text(), "w");
  EXPECT_NEAR(t.Number(0, 0), 0.1234567890123, 1e-15);
  EXPECT_EQ(t.Field(0, 1), "s,t");
  CsvWriter bad({"a", "b"});
  bad.Add(1.0);
  EXPECT_THROW(bad.EndRow(), Error);
}

}  // namespace
}  // namespace starcal
