// Image input for the official preprocessing: reading frames as the authors' dataset does
// (cv::imread IMREAD_COLOR | IMREAD_IGNORE_ORIENTATION, BGR) and the exact affine crop
// (cv::cvtColor BGR->RGB when COLOR_RGB, cv::warpAffine INTER_LINEAR, constant 0 border).
//
// LibTorch-free. Thread-safe; load_image blocks on file I/O.
#pragma once

#include <opencv2/core/mat.hpp>

#include <string>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::inference {

// An input image, PNG or JPEG decoded from memory (an 8K PNG: ~100 MiB).
inline constexpr InputLimits kImageInput{"image", std::uint64_t{256} << 20};

// 8-bit 3-channel BGR image; kNotFound / kInvalidInput naming the file when unreadable.
Result<cv::Mat> load_image(const std::string& path);

// The network-size uint8 crop, channels RGB when `to_rgb` (else BGR as given). The reference
// form of the official order (full-frame cvtColor, then warpAffine); the Pipeline uses warp_crop.
cv::Mat crop_exact(const cv::Mat& bgr, const Affine2x3& affine, int net_width, int net_height,
                   bool to_rgb);

// The same warp with the channels left as given, into `out`, whose buffer is reused when it
// already has the network size and type. Bilinear interpolation treats channels independently,
// so swapping them afterwards at network size (InputNormalizer) equals crop_exact(.., true) bit
// for bit while touching only the crop's pixels instead of converting the whole raw frame.
void warp_crop(const cv::Mat& frame, const Affine2x3& affine, int net_width, int net_height,
               cv::Mat& out);

}  // namespace mvpd::inference
