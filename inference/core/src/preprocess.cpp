#include "mvpd/inference/core/preprocess.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <vector>

namespace mvpd::inference {
namespace {

constexpr int kAbBits = 10;    // OpenCV AB_BITS
constexpr int kInterBits = 5;  // INTER_BITS
constexpr int kTab = 1 << kInterBits;
constexpr int kCoefBits = 15;  // INTER_REMAP_COEF_BITS

int round_even(double v) {
  return static_cast<int>(std::nearbyint(v));
}

}  // namespace

at::Tensor warp_affine_linear_u8(const at::Tensor& frame, const Affine2x3& affine, int out_w,
                                 int out_h) {
  TORCH_CHECK(frame.dim() == 3 && frame.scalar_type() == at::kByte,
              "frame must be [H, W, C] uint8");
  const int64_t H = frame.size(0), W = frame.size(1), C = frame.size(2);
  // cv::warpAffine inverts the forward map exactly this way (imgwarp.cpp).
  double M[6] = {affine[0], affine[1], affine[2], affine[3], affine[4], affine[5]};
  {
    double D = M[0] * M[4] - M[1] * M[3];
    D = D != 0 ? 1. / D : 0;
    const double A11 = M[4] * D, A22 = M[0] * D;
    M[0] = A11;
    M[1] *= -D;
    M[3] *= -D;
    M[4] = A22;
    const double b1 = -M[0] * M[2] - M[1] * M[5];
    const double b2 = -M[3] * M[2] - M[4] * M[5];
    M[2] = b1;
    M[5] = b2;
  }
  const int scale = 1 << kAbBits;
  const int round_delta = scale / kTab / 2;
  std::vector<int> adelta(out_w), bdelta(out_w), x0(out_h), y0(out_h);
  for (int x = 0; x < out_w; ++x) {
    adelta[x] = round_even(M[0] * x * scale);
    bdelta[x] = round_even(M[3] * x * scale);
  }
  for (int y = 0; y < out_h; ++y) {
    x0[y] = round_even((M[1] * y + M[2]) * scale) + round_delta;
    y0[y] = round_even((M[4] * y + M[5]) * scale) + round_delta;
  }
  const auto dev = frame.device();
  auto ints = at::TensorOptions().dtype(at::kLong);
  auto ad = at::tensor(std::vector<int64_t>(adelta.begin(), adelta.end()), ints).to(dev);
  auto bd = at::tensor(std::vector<int64_t>(bdelta.begin(), bdelta.end()), ints).to(dev);
  auto x0t = at::tensor(std::vector<int64_t>(x0.begin(), x0.end()), ints).to(dev);
  auto y0t = at::tensor(std::vector<int64_t>(y0.begin(), y0.end()), ints).to(dev);
  const int shift = 1 << (kAbBits - kInterBits);
  auto X = at::div(x0t.unsqueeze(1) + ad.unsqueeze(0), shift, "floor");  // [out_h, out_w]
  auto Y = at::div(y0t.unsqueeze(1) + bd.unsqueeze(0), shift, "floor");
  auto sx = at::div(X, kTab, "floor");
  auto sy = at::div(Y, kTab, "floor");
  auto ax = X - sx * kTab;
  auto ay = Y - sy * kTab;
  // Bilinear weights of OpenCV's table: (a/32)(b/32) * 2^15 is an exact integer, so no
  // sum-correction step ever applies.
  const int64_t unit = (int64_t{1} << kCoefBits) / (kTab * kTab);
  auto flat = frame.reshape({H * W, C}).to(at::kLong);
  at::Tensor acc = at::zeros({out_h * out_w, C}, flat.options());
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      auto cx = sx + dx, cy = sy + dy;
      auto valid = (cx >= 0) & (cx < W) & (cy >= 0) & (cy < H);
      auto idx = (cy.clamp(0, H - 1) * W + cx.clamp(0, W - 1)).reshape({-1});
      auto wx = dx ? ax : kTab - ax;
      auto wy = dy ? ay : kTab - ay;
      auto weight = (wx * wy * unit * valid.to(at::kLong)).reshape({-1, 1});
      acc = acc + flat.index_select(0, idx) * weight;
    }
  auto out = at::div(acc + (int64_t{1} << (kCoefBits - 1)), int64_t{1} << kCoefBits, "floor");
  return out.clamp(0, 255).to(at::kByte).reshape({out_h, out_w, C});
}

at::Tensor normalize_image(const at::Tensor& crop, bool swap_rb) {
  TORCH_CHECK(crop.dim() == 3 && crop.size(2) == 3, "crop must be [h, w, 3]");
  auto chw = crop.permute({2, 0, 1});
  if (swap_rb) chw = chw.flip({0});
  auto x = chw.to(at::kFloat).div(255);
  auto opts = x.options();
  auto mean = at::tensor(std::vector<float>{0.485f, 0.456f, 0.406f}, opts).view({3, 1, 1});
  auto std = at::tensor(std::vector<float>{0.229f, 0.224f, 0.225f}, opts).view({3, 1, 1});
  return x.sub(mean).div(std).contiguous();
}

InputNormalizer::InputNormalizer() {
  // A 1 x 256 "crop" holding every byte value in every channel, normalised by the very function
  // the official path uses: the table cannot drift from normalize_image.
  auto ramp = at::arange(256, at::TensorOptions().dtype(at::kLong)).to(at::kByte);
  auto crop = ramp.view({1, 256, 1}).expand({1, 256, 3}).contiguous();
  auto table = normalize_image(crop, false);  // [3, 1, 256]
  auto a = table.accessor<float, 3>();
  for (int c = 0; c < 3; ++c)
    for (int u = 0; u < 256; ++u) lut_[c * 256 + u] = a[c][0][u];
}

void InputNormalizer::operator()(const std::uint8_t* crop, int w, int h, std::size_t stride,
                                 bool swap_rb, float* out) const {
  const std::size_t plane = static_cast<std::size_t>(w) * h;
  float* planes[3] = {out, out + plane, out + 2 * plane};
  // Network channel c reads crop channel src[c] (reversed for the official COLOR_RGB flag).
  const int src[3] = {swap_rb ? 2 : 0, 1, swap_rb ? 0 : 2};
  const float* lut0 = lut_.data();
  const float* lut1 = lut_.data() + 256;
  const float* lut2 = lut_.data() + 512;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = crop + static_cast<std::size_t>(y) * stride;
    const std::size_t o = static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* px = row + 3 * x;
      planes[0][o + x] = lut0[px[src[0]]];
      planes[1][o + x] = lut1[px[src[1]]];
      planes[2][o + x] = lut2[px[src[2]]];
    }
  }
}

}  // namespace mvpd::inference
