#include "starcal/core/csv.h"

#include <cmath>
#include <cstdlib>
#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"

namespace starcal {

namespace {
std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(field);
      field.clear();
    } else {
      field.push_back(c);
    }
  }
  out.push_back(field);
  for (auto& f : out) {
    const size_t b = f.find_first_not_of(" \t");
    const size_t e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? std::string() : f.substr(b, e - b + 1);
  }
  return out;
}
}  // namespace

bool CsvTable::AddLine(std::string line, size_t line_no) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.find('\0') != std::string::npos)
    throw InputError(fmt::format("{}:{}", source_, line_no), "binary data in a CSV file");
  if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') return false;
  auto fields = SplitFields(line);
  if (header_.empty()) {
    header_ = fields;
    for (size_t i = 0; i < fields.size(); ++i) index_[fields[i]] = i;
    return true;
  }
  if (fields.size() != header_.size())
    throw InputError(fmt::format("{}:{}", source_, line_no),
                     fmt::format("{} fields where the header has {}", fields.size(), header_.size()));
  rows_.push_back(std::move(fields));
  lines_.push_back(line_no);
  return true;
}

namespace {
// A UTF-8 byte order mark (spreadsheets write one) is not part of the first column's name.
bool StartsWithByteOrderMark(const std::string& text) {
  return text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0;
}
}  // namespace

CsvTable CsvTable::Parse(const std::string& text, const std::string& source) {
  CsvTable t;
  t.source_ = source;
  std::istringstream in(StartsWithByteOrderMark(text) ? text.substr(3) : text);
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) t.AddLine(std::move(line), ++line_no);
  if (t.header_.empty()) throw InputError(source, "empty CSV file (no header row)");
  return t;
}

CsvTable CsvTable::Read(const std::string& path) {
  return Parse(ReadFile(path), path);
}

void CsvTable::ReadInPieces(const std::string& path, size_t rows_per_piece,
                            const std::function<void(const CsvTable&)>& visit) {
  CheckInputFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  CsvTable t;
  t.source_ = path;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    if (line_no == 0 && StartsWithByteOrderMark(line)) line.erase(0, 3);
    t.AddLine(std::move(line), ++line_no);
    if (t.rows_.size() >= std::max<size_t>(rows_per_piece, 1)) {
      visit(t);
      t.rows_.clear();
      t.lines_.clear();
    }
  }
  if (in.bad()) throw InputError(path, "cannot read file");
  if (t.header_.empty()) throw InputError(path, "empty CSV file (no header row)");
  visit(t);
}

size_t CsvTable::Column(const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) throw InputError(source_, fmt::format("missing column '{}'", name));
  return it->second;
}

double CsvTable::Number(size_t row, size_t column) const {
  const std::string& s = rows_[row][column];
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
    throw InputError(fmt::format("{}:{}", source_, lines_[row]),
                     fmt::format("column '{}' is not a finite number: '{}'", header_[column], s));
  return v;
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  return fmt::format("{}", value);
}

CsvWriter::CsvWriter(const std::vector<std::string>& header) : num_columns_(header.size()) {
  for (size_t i = 0; i < header.size(); ++i) {
    if (i) text_ += ',';
    text_ += header[i];
  }
  text_ += '\n';
}

CsvWriter& CsvWriter::Add(const std::string& field) {
  if (fields_in_row_++) text_ += ',';
  if (field.find_first_of(",\"") != std::string::npos) {
    text_ += '"';
    for (char c : field)
      if (c != '"') text_ += c;
    text_ += '"';
  } else {
    text_ += field;
  }
  return *this;
}

CsvWriter& CsvWriter::Add(double value) { return Add(FormatNumber(value)); }
CsvWriter& CsvWriter::Add(long long value) { return Add(std::to_string(value)); }

void CsvWriter::FlushTo(AtomicFileWriter& out) {
  out.Write(text_);
  text_.clear();
}

void CsvWriter::EndRow() {
  if (fields_in_row_ != num_columns_)
    throw Error(fmt::format("CSV row with {} fields, header has {}", fields_in_row_, num_columns_));
  text_ += '\n';
  fields_in_row_ = 0;
}

}  // namespace starcal
