// FITS reading and 16-bit writing through CFITSIO.
#include <fcntl.h>
#include <fitsio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/core/input_file.h"
#include "starcal/core/output_set.h"
#include "starcal/image/image_io.h"
#include "starcal/image/reader_checks.h"

namespace starcal::image {
namespace {

std::string FitsStatusText(int status) {
  char text[FLEN_STATUS] = {};
  fits_get_errstatus(status, text);
  fits_clear_errmsg();
  return std::string(text) + " (CFITSIO status " + std::to_string(status) + ")";
}

// Closes the file on scope exit.
struct FitsCloser {
  fitsfile* file = nullptr;
  ~FitsCloser() {
    int status = 0;
    if (file != nullptr) fits_close_file(file, &status);
  }
};

// Header value text without FITS string quotes.
std::string UnquoteFits(const std::string& value) {
  if (value.size() < 2 || value.front() != '\'') return value;
  std::string out;
  for (size_t i = 1; i < value.size(); ++i) {
    if (value[i] == '\'') {
      if (i + 1 < value.size() && value[i + 1] == '\'') {
        out += '\'';
        ++i;
        continue;
      }
      break;
    }
    out += value[i];
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

void ReadHeader(fitsfile* file, Image* image) {
  int status = 0, count = 0, more = 0;
  fits_get_hdrspace(file, &count, &more, &status);
  for (int i = 1; i <= count && status == 0; ++i) {
    char name[FLEN_KEYWORD] = {}, value[FLEN_VALUE] = {}, comment[FLEN_COMMENT] = {};
    fits_read_keyn(file, i, name, value, comment, &status);
    const std::string key = name;
    if (key.empty() || key == "COMMENT" || key == "HISTORY" || key == "END") continue;
    image->metadata()[key] = UnquoteFits(value);
  }
}

bool IsFitsKeyword(const std::string& key) {
  if (key.empty() || key.size() > 8) return false;
  for (char c : key) {
    if (!(std::isupper(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  }
  static const char* kStructural[] = {"SIMPLE", "BITPIX", "NAXIS", "NAXIS1", "NAXIS2", "NAXIS3",
                                      "EXTEND", "BZERO", "BSCALE", "BLANK", "END", "CHECKSUM", "DATASUM", "FORMAT", "PCOUNT", "GCOUNT", "XTENSION"};
  for (const char* s : kStructural) {
    if (key == s) return false;
  }
  return true;
}

// A descriptor closed on scope exit.
struct FdCloser {
  int fd = -1;
  ~FdCloser() {
    if (fd >= 0) ::close(fd);
  }
};

// Reads `bytes` bytes at `offset` of `fd` into `dest`; throws InputError naming `path` when the
// file ends first or cannot be read.
void ReadAt(int fd, const std::string& path, char* dest, size_t bytes, long long offset) {
  while (bytes > 0) {
    const ssize_t got = ::pread(fd, dest, bytes, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw InputError(path, std::string("cannot read FITS pixels: ") + std::strerror(errno));
    if (got == 0) throw InputError(path, "cannot read FITS pixels: truncated FITS file");
    dest += got;
    bytes -= static_cast<size_t>(got);
    offset += got;
  }
}

// Hashes bytes [begin, end) of `fd` into `checksum` (an uninitialised buffer of at most 1 MiB:
// FITS headers and trailers are a few 2880-byte blocks).
void HashRange(int fd, const std::string& path, long long begin, long long end, ReadChecksum* checksum) {
  if (end <= begin) return;
  const size_t size = static_cast<size_t>(std::min<long long>(end - begin, 1 << 20));
  std::unique_ptr<char[]> block(new char[size]);
  for (long long at = begin; at < end;) {
    const size_t want = static_cast<size_t>(std::min<long long>(end - at, static_cast<long long>(size)));
    ReadAt(fd, path, block.get(), want, at);
    checksum->Update(block.get(), want);
    at += static_cast<long long>(want);
  }
}

// The pixels of a 16-bit unsigned image (BITPIX 16, BZERO 32768, BSCALE 1) read straight into
// `pixels` (n values) from byte `data_start` of the file, without CFITSIO's buffers: big-endian
// int16 to uint16 is a byte swap and a flip of the sign bit, done in 1 MiB blocks while they are
// in the cache. The whole file is hashed on the way when ReadChecksum is active (core/file_checksum.h),
// so the provenance checksum does not read it again. Returns false (nothing read) unless the file
// is a plain FITS file (starts "SIMPLE  ="; not one CFITSIO decompresses on opening).
bool ReadUnsigned16(const std::string& path, long long data_start, long long n, uint16_t* pixels) {
  FdCloser file;
  file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (file.fd < 0) throw InputError(path, std::string("cannot open FITS file: ") + std::strerror(errno));
  char magic[9] = {};
  if (::pread(file.fd, magic, sizeof(magic), 0) != static_cast<ssize_t>(sizeof(magic)) ||
      std::memcmp(magic, "SIMPLE  =", sizeof(magic)) != 0)
    return false;
  ReadChecksum checksum(path, file.fd);
  struct stat st {};
  const long long file_bytes = ::fstat(file.fd, &st) == 0 ? static_cast<long long>(st.st_size) : -1;
  if (checksum.active()) HashRange(file.fd, path, 0, data_start, &checksum);
  constexpr long long kBlockPixels = (1 << 20) / 2;
  for (long long first = 0; first < n; first += kBlockPixels) {
    const long long count = std::min(kBlockPixels, n - first);
    uint16_t* block = pixels + first;
    ReadAt(file.fd, path, reinterpret_cast<char*>(block), static_cast<size_t>(count) * 2, data_start + 2 * first);
    checksum.Update(block, static_cast<size_t>(count) * 2);
    for (long long i = 0; i < count; ++i) block[i] = static_cast<uint16_t>(__builtin_bswap16(block[i]) ^ 0x8000u);
  }
  if (checksum.active()) {
    HashRange(file.fd, path, data_start + 2 * n, file_bytes, &checksum);
    checksum.Finish();
  }
  return true;
}

}  // namespace

Image ReadFits(const std::string& path) {
  CheckInputFile(path);
  FitsCloser closer;
  int status = 0;
  // fits_open_diskfile: the name is a plain path (no CFITSIO extended-filename syntax).
  if (fits_open_diskfile(&closer.file, path.c_str(), READONLY, &status)) {
    closer.file = nullptr;
    throw InputError(path, "cannot open FITS file: " + FitsStatusText(status));
  }
  int hdu_count = 0;
  if (fits_get_num_hdus(closer.file, &hdu_count, &status)) {
    throw InputError(path, "corrupt FITS file: " + FitsStatusText(status));
  }
  for (int hdu = 1; hdu <= hdu_count; ++hdu) {
    int hdu_type = 0;
    if (fits_movabs_hdu(closer.file, hdu, &hdu_type, &status)) {
      throw InputError(path, "corrupt FITS HDU " + std::to_string(hdu) + ": " + FitsStatusText(status));
    }
    if (hdu_type != IMAGE_HDU) continue;
    int bitpix = 0, naxis = 0;
    long naxes[3] = {0, 0, 0};
    if (fits_get_img_param(closer.file, 3, &bitpix, &naxis, naxes, &status)) {
      throw InputError(path, "corrupt FITS image header: " + FitsStatusText(status));
    }
    if (naxis == 0) continue;  // no data in this HDU
    if (naxis < 2) throw InputError(path, "FITS image has NAXIS = " + std::to_string(naxis) + ", need 2");
    if (naxis > 3 || (naxis == 3 && naxes[2] != 1)) {
      throw InputError(path, "FITS data cube (NAXIS = " + std::to_string(naxis) + ") is not supported");
    }
    internal::CheckImageSize(path, naxes[0], naxes[1], PixelFormat::kFloat32);  // the larger storage
    LONGLONG header_start = 0, data_start = 0, data_end = 0;
    {  // the data must fit in the file (FITS data are never compressed in an image HDU)
      fits_get_hduaddrll(closer.file, &header_start, &data_start, &data_end, &status);
      std::error_code ignored;
      const auto file_size = std::filesystem::file_size(path, ignored);
      const long long needed = data_start + static_cast<long long>(naxes[0]) * naxes[1] * (std::abs(bitpix) / 8);
      if (status == 0 && !ignored && static_cast<long long>(file_size) < needed) {
        throw InputError(path, "truncated FITS file: " + std::to_string(file_size) + " bytes, the image needs " +
                                   std::to_string(needed));
      }
      if (status != 0) data_start = -1;  // unknown: CFITSIO reads the pixels
      status = 0;
    }
    int equivalent_type = 0;
    fits_get_img_equivtype(closer.file, &equivalent_type, &status);
    if (bitpix != BYTE_IMG && bitpix != SHORT_IMG && bitpix != LONG_IMG && bitpix != FLOAT_IMG &&
        bitpix != DOUBLE_IMG) {
      throw InputError(path, "unsupported FITS BITPIX " + std::to_string(bitpix));
    }
    const PixelFormat format = equivalent_type == BYTE_IMG     ? PixelFormat::kUint8
                               : equivalent_type == USHORT_IMG ? PixelFormat::kUint16
                                                               : PixelFormat::kFloat32;
    // Every pixel is read below (or the read throws): no zero fill.
    Image image = Image::Uninitialised(static_cast<int>(naxes[0]), static_cast<int>(naxes[1]), format);
    ReadHeader(closer.file, &image);
    long first_pixel[3] = {1, 1, 1};
    const long long n = static_cast<long long>(naxes[0]) * naxes[1];
    int any_null = 0;
    const bool tile_compressed = fits_is_compressed_image(closer.file, &status) != 0 || status != 0;
    status = 0;
    if (format == PixelFormat::kUint16 && bitpix == SHORT_IMG && data_start >= 0 && !tile_compressed &&
        ReadUnsigned16(path, data_start, n, image.u16_row(0))) {
      // read without CFITSIO's buffers
    } else if (format == PixelFormat::kUint16 && bitpix == SHORT_IMG) {
      // BZERO 32768, BSCALE 1: read the stored int16 unscaled and flip the sign bit, 3-4x faster
      // than CFITSIO's scaled conversion to TUSHORT.
      fits_set_bscale(closer.file, 1.0, 0.0, &status);
      fits_read_pix(closer.file, TSHORT, first_pixel, n, nullptr, image.u16_row(0), &any_null, &status);
      uint16_t* pixels = image.u16_row(0);
      for (long long i = 0; i < n; ++i) pixels[i] ^= 0x8000u;
    } else if (image.is_integer()) {
      fits_read_pix(closer.file, TUSHORT, first_pixel, n, nullptr, image.u16_row(0), &any_null, &status);
    } else {
      fits_read_pix(closer.file, TFLOAT, first_pixel, n, nullptr, image.f32_row(0), &any_null, &status);
    }
    if (status != 0) throw InputError(path, "cannot read FITS pixels (truncated or corrupt?): " + FitsStatusText(status));
    internal::CountBlankPixels(path, &image);
    image.metadata()["FORMAT"] = "fits";
    image.metadata()["BITPIX"] = std::to_string(bitpix);
    return image;
  }
  throw InputError(path, "FITS file has no image HDU with data");
}

void WriteFits16(const std::string& path, const Image& image) {
  if (!image.is_integer()) throw OptionsError("WriteFits16: " + path + ": image is float32, need uint8/uint16");
  if (image.empty()) throw OptionsError("WriteFits16: " + path + ": empty image");
  const std::string temp_path = path + ".tmp-fits";
  std::remove(temp_path.c_str());
  FitsCloser closer;
  int status = 0;
  auto fail = [&](const std::string& what) {
    const std::string reason = FitsStatusText(status);
    if (closer.file != nullptr) {
      int ignored = 0;
      fits_close_file(closer.file, &ignored);
      closer.file = nullptr;
    }
    std::remove(temp_path.c_str());
    throw Error(path + ": cannot " + what + ": " + reason);
  };
  // A leading '!' would mean "overwrite"; the temp file was removed above, so a plain name is used.
  if (fits_create_diskfile(&closer.file, temp_path.c_str(), &status)) {
    closer.file = nullptr;
    fail("create FITS file");
  }
  long naxes[2] = {image.width_px(), image.height_px()};
  if (fits_create_img(closer.file, USHORT_IMG, 2, naxes, &status)) fail("create FITS image");
  for (const auto& [key, value] : image.metadata()) {
    if (!IsFitsKeyword(key)) continue;
    const std::optional<double> number = image.MetadataNumber(key);
    if (number) {
      double v = *number;
      fits_update_key(closer.file, TDOUBLE, key.c_str(), &v, nullptr, &status);
    } else {
      fits_update_key(closer.file, TSTRING, key.c_str(), const_cast<char*>(value.c_str()), nullptr, &status);
    }
    if (status) fail("write keyword " + key);
  }
  long first_pixel[2] = {1, 1};
  const long long n = static_cast<long long>(image.width_px()) * image.height_px();
  if (fits_write_pix(closer.file, TUSHORT, first_pixel, n, const_cast<uint16_t*>(image.u16_row(0)), &status)) {
    fail("write FITS pixels");
  }
  if (fits_close_file(closer.file, &status)) {
    closer.file = nullptr;
    fail("close FITS file");
  }
  closer.file = nullptr;
  if (std::rename(temp_path.c_str(), path.c_str()) != 0) {
    std::remove(temp_path.c_str());
    throw Error(path + ": cannot rename temporary FITS file into place");
  }
  RecordWrittenFile(path);
}

}  // namespace starcal::image
