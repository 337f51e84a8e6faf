// Format dispatch by magic bytes, and checks shared by the readers.
#include <cmath>
#include <fstream>
#include <new>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"
#include "starcal/image/image_io.h"

namespace starcal::image {

const char* FileFormatName(FileFormat format) {
  switch (format) {
    case FileFormat::kFits: return "fits";
    case FileFormat::kTiff: return "tiff";
    case FileFormat::kPng: return "png";
    case FileFormat::kJpeg: return "jpeg";
    case FileFormat::kUnknown: break;
  }
  return "unknown";
}

FileFormat FormatFromMagic(const std::string& b) {
  auto starts = [&b](const char* magic, size_t n) { return b.size() >= n && b.compare(0, n, magic, n) == 0; };
  if (starts("SIMPLE  =", 9)) return FileFormat::kFits;
  if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4)) {
    return FileFormat::kTiff;
  }
  if (starts("\x89PNG\r\n\x1a\n", 8)) return FileFormat::kPng;
  if (starts("\xFF\xD8\xFF", 3)) return FileFormat::kJpeg;
  return FileFormat::kUnknown;
}

Image ReadImage(const std::string& path, const ReadOptions& options) {
  if (CheckInputFile(path) > kMaxInputFileBytes)
    throw InputError(path, "more than the " + ByteCountText(kMaxInputFileBytes) + " an input file may have");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  char head[16] = {};
  in.read(head, sizeof(head));
  const std::string first(head, static_cast<size_t>(in.gcount()));
  if (first.empty()) throw InputError(path, "file is empty");
  try {
    switch (FormatFromMagic(first)) {
      case FileFormat::kFits: return ReadFits(path);
      case FileFormat::kTiff: return ReadTiff(path, options);
      case FileFormat::kPng: return ReadPng(path, options);
      case FileFormat::kJpeg: return ReadJpeg(path, options);
      case FileFormat::kUnknown: break;
    }
  } catch (const std::bad_alloc&) {
    throw InputError(path, "image too large for the memory available");
  }
  throw InputError(path, "not a FITS, TIFF, PNG or JPEG file (unrecognised magic bytes)");
}

}  // namespace starcal::image
