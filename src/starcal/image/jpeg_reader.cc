// JPEG reading through libjpeg; errors longjmp back here, warnings count as corrupt data.
#include <cstdio>  // jpeglib.h needs FILE and size_t first
#include <jpeglib.h>

#include <algorithm>
#include <csetjmp>
#include <string>
#include <vector>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/image/colour.h"
#include "starcal/image/image_io.h"
#include "starcal/image/reader_checks.h"

namespace starcal::image {
namespace {

struct JpegErrorManager {
  jpeg_error_mgr base;  // first member: libjpeg passes a pointer to it
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
  int warnings = 0;
};

void JpegErrorExit(j_common_ptr info) {
  auto* manager = reinterpret_cast<JpegErrorManager*>(info->err);
  (*info->err->format_message)(info, manager->message);
  std::longjmp(manager->jump, 1);
}

void JpegEmitMessage(j_common_ptr info, int level) {
  if (level >= 0) return;  // trace messages
  auto* manager = reinterpret_cast<JpegErrorManager*>(info->err);
  if (manager->warnings++ == 0) (*info->err->format_message)(info, manager->message);
}

void JpegSilent(j_common_ptr) {}

}  // namespace

Image ReadJpeg(const std::string& path, const ReadOptions& options) {
  const std::string bytes = ReadFile(path);
  if (bytes.empty()) throw InputError(path, "file is empty");
  jpeg_decompress_struct info;
  JpegErrorManager errors;
  info.err = jpeg_std_error(&errors.base);
  errors.base.error_exit = JpegErrorExit;
  errors.base.emit_message = JpegEmitMessage;
  errors.base.output_message = JpegSilent;
  Image image;  // created before setjmp; a longjmp only lands in this frame
  std::vector<uint8_t> row;
  if (setjmp(errors.jump)) {
    jpeg_destroy_decompress(&info);
    throw InputError(path, std::string("corrupt JPEG: ") + errors.message);
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  jpeg_read_header(&info, TRUE);
  if (info.data_precision != 8) {
    jpeg_destroy_decompress(&info);
    throw InputError(path, "unsupported JPEG precision " + std::to_string(info.data_precision) + " bits (need 8)");
  }
  try {  // before jpeg_start_decompress, which allocates (a progressive file: every coefficient)
    // libjpeg's own buffers: up to one 16-bit coefficient per component and pixel.
    internal::CheckImageSize(path, info.image_width, info.image_height, PixelFormat::kUint8,
                             2LL * std::max(1, info.num_components));
  } catch (const InputError&) {
    jpeg_destroy_decompress(&info);
    throw;
  }
  // kSum: libjpeg converts colour (YCbCr/RGB) to luminance; a channel: decoded as RGB, one taken.
  const bool colour = info.num_components > 1;
  const int channel = colour ? ChannelIndex(options.channel) : -1;
  if (channel >= 0 && info.num_components != 3) {
    jpeg_destroy_decompress(&info);
    throw InputError(path, std::string("cannot take the ") + ColourChannelName(options.channel) + " channel of a " +
                               std::to_string(info.num_components) + "-component JPEG (need RGB / YCbCr)");
  }
  info.out_color_space = channel >= 0 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_start_decompress(&info);
  const long long width = info.output_width, height = info.output_height;
  const int components = channel >= 0 ? 3 : 1;
  if (width <= 0 || height <= 0 || width * height > (1LL << 28) || info.output_components != components) {
    jpeg_destroy_decompress(&info);
    throw InputError(path, "unsupported JPEG size or layout");
  }
  // A JPEG's entropy-coded data takes at least about one bit per 8x8 block (Huffman DC codes),
  // i.e. <= 512 px per byte; 8192 px per byte leaves room for arithmetic coding. A tiny file
  // declaring a huge frame is corrupt: refuse it before allocating and decoding padding.
  if (width * height > 8192LL * static_cast<long long>(bytes.size())) {
    jpeg_destroy_decompress(&info);
    throw InputError(path, "corrupt JPEG: header declares " + std::to_string(width) + " x " +
                               std::to_string(height) + " px, more than " + std::to_string(bytes.size()) +
                               " bytes can hold");
  }
  image = Image(static_cast<int>(width), static_cast<int>(height), PixelFormat::kUint8);
  row.resize(width * components);
  while (info.output_scanline < info.output_height) {
    JSAMPROW row_pointer = row.data();
    const int y = static_cast<int>(info.output_scanline);
    if (jpeg_read_scanlines(&info, &row_pointer, 1) != 1) break;
    if (errors.warnings > 0) break;  // corrupt or truncated data: an error below, stop decoding padding
    uint16_t* out = image.u16_row(y);
    const int c = std::max(channel, 0);
    for (long long x = 0; x < width; ++x) out[x] = row[x * components + c];
  }
  if (errors.warnings > 0) {  // stopped early: finishing would be an error of its own
    jpeg_destroy_decompress(&info);
    throw InputError(path, std::string("corrupt JPEG data: ") + errors.message);
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  if (errors.warnings > 0) throw InputError(path, std::string("corrupt JPEG data: ") + errors.message);
  image.metadata()["FORMAT"] = "jpeg";
  image.metadata()["BITPIX"] = "8";
  if (channel >= 0) image.metadata()["CHANNELS"] = ColourChannelName(options.channel);
  else if (colour) image.metadata()["CHANNELS"] = "luminance Y";
  else NoteGreyChannel(options.channel, &image);
  return image;
}

}  // namespace starcal::image
