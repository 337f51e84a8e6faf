#include "starcal/catalog/text_input.h"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"

namespace starcal::catalog {

namespace {

bool IsGzip(const std::string& bytes) {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
         static_cast<unsigned char>(bytes[1]) == 0x8b;
}

std::string Gunzip(const std::string& path, const std::string& compressed) {
  std::string out;
  out.reserve(std::min(compressed.size() * 4, kMaxInputFileBytes));
  z_stream stream;
  std::memset(&stream, 0, sizeof stream);
  // 16 + MAX_WBITS: expect a gzip header and trailer.
  if (inflateInit2(&stream, 16 + MAX_WBITS) != Z_OK) {
    throw InputError(path, "cannot initialise gzip decompression");
  }
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  stream.avail_in = static_cast<uInt>(compressed.size());
  char buffer[1 << 16];
  int status = Z_OK;
  while (true) {
    stream.next_out = reinterpret_cast<Bytef*>(buffer);
    stream.avail_out = sizeof buffer;
    status = inflate(&stream, Z_NO_FLUSH);
    out.append(buffer, sizeof buffer - stream.avail_out);
    if (out.size() > kMaxInputFileBytes) {  // a gzip bomb, or a catalogue far beyond any real one
      inflateEnd(&stream);
      throw InputError(path, "inflates to more than " + ByteCountText(kMaxInputFileBytes) +
                                 ", the limit for an input file");
    }
    if (status == Z_STREAM_END) {
      // Another gzip member may follow (concatenated files).
      if (stream.avail_in > 0 && stream.avail_in >= 2 && stream.next_in[0] == 0x1f &&
          stream.next_in[1] == 0x8b) {
        inflateReset(&stream);
        continue;
      }
      break;
    }
    if (status != Z_OK) break;
    if (stream.avail_in == 0 && stream.avail_out != 0) {
      status = Z_BUF_ERROR;  // input exhausted before the end of the stream
      break;
    }
  }
  const std::string message = stream.msg ? stream.msg : "";
  inflateEnd(&stream);
  if (status != Z_STREAM_END) {
    if (status == Z_BUF_ERROR) {
      throw InputError(path, "gzip data is truncated (unexpected end of compressed stream)");
    }
    throw InputError(path, "gzip data is corrupt" + (message.empty() ? "" : " (" + message + ")"));
  }
  return out;
}

}  // namespace

std::string ReadMaybeGzipped(const std::string& path) {
  std::string bytes = ReadFile(path);
  if (IsGzip(bytes)) return Gunzip(path, bytes);
  return bytes;
}

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    size_t stop = end;
    if (stop > start && text[stop - 1] == '\r') --stop;
    lines.push_back(text.substr(start, stop - start));
    start = end + 1;
  }
  return lines;
}

std::vector<std::string_view> SplitFields(std::string_view line, char separator) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t end = line.find(separator, start);
    if (end == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, end - start));
    start = end + 1;
  }
}

std::string_view TrimBlanks(std::string_view field) {
  size_t begin = 0;
  size_t end = field.size();
  while (begin < end && (field[begin] == ' ' || field[begin] == '\t')) ++begin;
  while (end > begin && (field[end - 1] == ' ' || field[end - 1] == '\t')) --end;
  return field.substr(begin, end - begin);
}

std::string_view FixedColumns(std::string_view line, size_t first_column, size_t last_column) {
  if (first_column == 0 || line.size() < first_column) return {};
  return line.substr(first_column - 1, last_column - first_column + 1);
}

bool ParseDouble(std::string_view field, double* value) {
  field = TrimBlanks(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  double parsed = 0.0;
  const auto result = std::from_chars(field.data(), field.data() + field.size(), parsed);
  if (result.ec != std::errc() || result.ptr != field.data() + field.size()) return false;
  if (!std::isfinite(parsed)) return false;
  *value = parsed;
  return true;
}

bool ParseInteger(std::string_view field, long long* value) {
  field = TrimBlanks(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  long long parsed = 0;
  const auto result = std::from_chars(field.data(), field.data() + field.size(), parsed);
  if (result.ec != std::errc() || result.ptr != field.data() + field.size()) return false;
  *value = parsed;
  return true;
}

void MalformedLines::Add(const std::string& path, size_t line_number, const std::string& problem) {
  if (count == 0) first = path + ":" + std::to_string(line_number) + ": " + problem;
  ++count;
}

void CheckMalformedFraction(const std::string& path, const MalformedLines& malformed,
                            size_t data_lines, size_t valid_records) {
  if (valid_records == 0) {
    throw InputError(path, malformed.count > 0
                               ? "no valid record (first problem: " + malformed.first + ")"
                               : "no data lines");
  }
  if (malformed.count * 10 > data_lines) {
    throw InputError(path, std::to_string(malformed.count) + " of " + std::to_string(data_lines) +
                               " lines are malformed (first: " + malformed.first +
                               "); wrong format or damaged file");
  }
}

}  // namespace starcal::catalog

namespace starcal::catalog {

std::string ReadFirstLine(const std::string& path, size_t max_length) {
  CheckInputFile(path);
  gzFile file = gzopen(path.c_str(), "rb");
  if (file == nullptr) throw InputError(path, "cannot open file");
  std::string line(max_length + 1, '\0');
  const char* got = gzgets(file, line.data(), static_cast<int>(line.size()));
  gzclose(file);
  if (got == nullptr) return "";
  line.resize(std::strlen(line.c_str()));
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return line;
}

}  // namespace starcal::catalog
