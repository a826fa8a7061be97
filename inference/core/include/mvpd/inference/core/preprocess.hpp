// The official input pipeline (JointsDataset.__getitem__) as tensor ops on the inference device,
// so a raw frame is uploaded once as uint8: affine crop to the network size reproducing
// cv::warpAffine(INTER_LINEAR, BORDER_CONSTANT 0) on uint8 bit for bit (its fixed-point inverse
// map with 5 fractional bits and 15-bit interpolation weights), optional BGR->RGB, /255 and
// ImageNet mean/std.
//
// Inference-internal header (includes ATen). Thread-safe; blocks for the device work.
#pragma once

#include <ATen/core/Tensor.h>

#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::inference {

// frame: [H, W, C] uint8 (any device). Returns [out_h, out_w, C] uint8 on the same device.
at::Tensor warp_affine_linear_u8(const at::Tensor& frame, const Affine2x3& affine, int out_w,
                                 int out_h);

// crop: [h, w, 3] uint8. Returns [3, h, w] float32: channels reversed when `swap_rb` (the
// official COLOR_RGB flag applied to an OpenCV BGR frame), /255, ImageNet mean/std.
at::Tensor normalize_image(const at::Tensor& crop, bool swap_rb);

}  // namespace mvpd::inference
