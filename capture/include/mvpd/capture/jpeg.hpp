// JPEG decoding straight into a frame buffer (libjpeg-turbo), for MJPEG cameras and recordings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/capture/frame.hpp"

namespace mvpd::capture {

// Decodes `size` bytes of JPEG into `out` (width*height pixels of kBgr8 or kGray8, rows `stride`
// bytes apart). The image must be exactly width x height. Errors (kIo, a sentence): not a JPEG,
// corrupt data, wrong size. Thread-safe; allocates only libjpeg's small state.
Status decode_jpeg(const std::uint8_t* data, std::size_t size, int width, int height,
                   PixelFormat out_format, std::uint8_t* out, int stride);

// Encodes an 8-bit image (kBgr8 or kGray8) at `quality` (1-100) into `out` (resized).
Status encode_jpeg(const std::uint8_t* pixels, int width, int height, int stride,
                   PixelFormat format, int quality, std::vector<std::uint8_t>& out);

}  // namespace mvpd::capture
