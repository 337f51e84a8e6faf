#pragma once
// Minimal CSV table: a header row naming the columns, then rows of comma-separated fields.
// Lines starting with '#' and blank lines are skipped. Errors name the file and line.
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

namespace starcal {

class CsvTable {
 public:
  // Parses text; `source` names it in errors (usually the file path). Throws InputError.
  static CsvTable Parse(const std::string& text, const std::string& source);
  // Reads and parses a file. Throws InputError when it cannot be read or parsed.
  static CsvTable Read(const std::string& path);
  // Reads a file of any size in pieces of at most `rows_per_piece` rows, so that a long table
  // (stars.csv of a long series) is never held whole: `visit` gets each piece as a table with
  // the file's header and line numbers (the last piece may have no rows). Same rules and errors
  // as Read, without Read's size limit.
  static void ReadInPieces(const std::string& path, size_t rows_per_piece,
                           const std::function<void(const CsvTable&)>& visit);

  const std::vector<std::string>& header() const { return header_; }
  size_t num_rows() const { return rows_.size(); }
  bool HasColumn(const std::string& name) const { return index_.count(name) > 0; }
  // Column index; throws InputError naming the file when the column is missing.
  size_t Column(const std::string& name) const;
  const std::string& Field(size_t row, size_t column) const { return rows_[row][column]; }
  // Field parsed as a finite double; throws InputError "<file>:<line>: ..." otherwise.
  double Number(size_t row, size_t column) const;
  // 1-based line number of a row in the source (for messages).
  size_t LineOf(size_t row) const { return lines_[row]; }
  const std::string& source() const { return source_; }

 private:
  // Parses one line (line_no 1-based) into the header or a row; false for a blank or comment line.
  bool AddLine(std::string line, size_t line_no);
  std::string source_;
  std::vector<std::string> header_;
  std::unordered_map<std::string, size_t> index_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<size_t> lines_;
};

// Builds CSV text row by row; numbers are written with enough digits to round-trip.
class CsvWriter {
 public:
  explicit CsvWriter(const std::vector<std::string>& header);
  CsvWriter& Add(const std::string& field);
  CsvWriter& Add(double value);
  CsvWriter& Add(long long value);
  CsvWriter& Add(int value) { return Add(static_cast<long long>(value)); }
  CsvWriter& Add(size_t value) { return Add(static_cast<long long>(value)); }
  // Ends the current row; throws Error if its field count differs from the header's.
  void EndRow();
  // The text of the rows not yet flushed.
  const std::string& text() const { return text_; }
  // Writes the text so far to `out` and clears it (a long table streamed to its file).
  void FlushTo(class AtomicFileWriter& out);

 private:
  size_t num_columns_;
  size_t fields_in_row_ = 0;
  std::string text_;
};

// Formats a double in the shortest form that reads back exactly ("nan" for NaN).
std::string FormatNumber(double value);

}  // namespace starcal
