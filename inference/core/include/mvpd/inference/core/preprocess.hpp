// The official input pipeline (JointsDataset.__getitem__) as tensor ops on the inference device,
// so a raw frame is uploaded once as uint8: affine crop to the network size reproducing
// cv::warpAffine(INTER_LINEAR, BORDER_CONSTANT 0) on uint8 bit for bit (its fixed-point inverse
// map with 5 fractional bits and 15-bit interpolation weights), optional BGR->RGB, /255 and
// ImageNet mean/std.
//
// Inference-internal header (includes ATen). Thread-safe; blocks for the device work.
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::inference {

// frame: [H, W, C] uint8 (any device). Returns [out_h, out_w, C] uint8 on the same device.
at::Tensor warp_affine_linear_u8(const at::Tensor& frame, const Affine2x3& affine, int out_w,
                                 int out_h);

// crop: [h, w, 3] uint8. Returns [3, h, w] float32: channels reversed when `swap_rb` (the
// official COLOR_RGB flag applied to an OpenCV BGR frame), /255, ImageNet mean/std.
at::Tensor normalize_image(const at::Tensor& crop, bool swap_rb);

// The host path's single pass from a network-size uint8 crop (interleaved, channels as the camera
// gave them) to the network input: the optional channel swap, HWC->CHW, /255 and mean/std fused
// into one table look-up per byte, written straight into the caller's (reused) input buffer.
// The table is normalize_image() applied to every byte value, so the result equals
// normalize_image(crop, swap_rb) bit for bit. Thread-safe after construction (read-only).
class InputNormalizer {
 public:
  InputNormalizer();  // computes the table with normalize_image (LibTorch, CPU)
  // crop: h rows of w*3 bytes, `stride` bytes apart. out: 3 contiguous float planes of h*w.
  void operator()(const std::uint8_t* crop, int w, int h, std::size_t stride, bool swap_rb,
                  float* out) const;

 private:
  std::array<float, 3 * 256> lut_{};  // lut_[c * 256 + u]: network channel c, byte value u
};

}  // namespace mvpd::inference
