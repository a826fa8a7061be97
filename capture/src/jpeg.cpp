#include "mvpd/capture/jpeg.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>

// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

namespace mvpd::capture {

namespace {

// libjpeg reports fatal errors through error_exit, which must not return: jump back.
struct ErrorManager {
  jpeg_error_mgr base;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void on_error(j_common_ptr info) {
  auto* mgr = reinterpret_cast<ErrorManager*>(info->err);
  (*info->err->format_message)(info, mgr->message);
  std::longjmp(mgr->jump, 1);
}

void on_message(j_common_ptr, int) {}  // warnings (e.g. premature end) are judged below

}  // namespace

Status decode_jpeg(const std::uint8_t* data, std::size_t size, int width, int height,
                   PixelFormat out_format, std::uint8_t* out, int stride) {
  if (size < 4 || data[0] != 0xFF || data[1] != 0xD8) {
    return make_error(ErrorCode::kIo, "not a JPEG image (no start-of-image marker)");
  }
  jpeg_decompress_struct info{};
  ErrorManager err{};
  info.err = jpeg_std_error(&err.base);
  err.base.error_exit = on_error;
  err.base.emit_message = on_message;
  // Locals modified after setjmp must not be relied on after the jump: only `info` is used.
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&info);
    return make_error(ErrorCode::kIo, std::string("corrupt JPEG: ") + err.message);
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, const_cast<unsigned char*>(data), static_cast<unsigned long>(size));
  jpeg_read_header(&info, TRUE);
  if (static_cast<int>(info.image_width) != width ||
      static_cast<int>(info.image_height) != height) {
    std::string msg = "JPEG image is " + std::to_string(info.image_width) + "x" +
                      std::to_string(info.image_height) + ", expected " + std::to_string(width) +
                      "x" + std::to_string(height);
    jpeg_destroy_decompress(&info);
    return make_error(ErrorCode::kIo, msg);
  }
  info.out_color_space = out_format == PixelFormat::kGray8 ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_start_decompress(&info);
  while (info.output_scanline < info.output_height) {
    JSAMPROW row = out + static_cast<std::size_t>(info.output_scanline) * stride;
    jpeg_read_scanlines(&info, &row, 1);
  }
  // A truncated stream decodes with grey fill and a warning; count it as corrupt.
  const long warnings = info.err->num_warnings;
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  if (warnings > 0) return make_error(ErrorCode::kIo, "corrupt JPEG: truncated or damaged data");
  return {};
}

Status encode_jpeg(const std::uint8_t* pixels, int width, int height, int stride,
                   PixelFormat format, int quality, std::vector<std::uint8_t>& out) {
  jpeg_compress_struct info{};
  ErrorManager err{};
  info.err = jpeg_std_error(&err.base);
  err.base.error_exit = on_error;
  unsigned char* buffer = nullptr;
  unsigned long length = 0;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&info);
    std::free(buffer);
    return make_error(ErrorCode::kInternal, std::string("JPEG encoding failed: ") + err.message);
  }
  jpeg_create_compress(&info);
  jpeg_mem_dest(&info, &buffer, &length);
  info.image_width = static_cast<JDIMENSION>(width);
  info.image_height = static_cast<JDIMENSION>(height);
  const bool gray = format == PixelFormat::kGray8;
  info.input_components = gray ? 1 : 3;
  info.in_color_space = gray ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_set_defaults(&info);
  jpeg_set_quality(&info, quality, TRUE);
  jpeg_start_compress(&info, TRUE);
  while (info.next_scanline < info.image_height) {
    JSAMPROW row =
        const_cast<std::uint8_t*>(pixels) + static_cast<std::size_t>(info.next_scanline) * stride;
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  out.assign(buffer, buffer + length);
  jpeg_destroy_compress(&info);
  std::free(buffer);
  return {};
}

}  // namespace mvpd::capture
