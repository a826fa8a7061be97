#include "mvpd/inference/model/view_geometry.hpp"

#include <cmath>
#include <utility>

namespace mvpd::inference {
namespace {

// cv::solve(A, B, X, DECOMP_LU) for the 6x6 system of cv::getAffineTransform: OpenCV's LUImpl
// (partial pivoting, reciprocal pivots), reproduced so the crop matrix matches OpenCV's.
void lu_solve(double a[6][6], double b[6]) {
  const int m = 6;
  for (int i = 0; i < m; ++i) {
    int k = i;
    for (int j = i + 1; j < m; ++j)
      if (std::abs(a[j][i]) > std::abs(a[k][i])) k = j;
    if (std::abs(a[k][i]) < 1e-16) {
      for (int j = 0; j < m; ++j) b[j] = 0;
      return;  // degenerate: OpenCV returns a zero matrix
    }
    if (k != i) {
      for (int j = i; j < m; ++j) std::swap(a[i][j], a[k][j]);
      std::swap(b[i], b[k]);
    }
    const double d = -1 / a[i][i];
    for (int j = i + 1; j < m; ++j) {
      const double alpha = a[j][i] * d;
      for (int c = i + 1; c < m; ++c) a[j][c] += alpha * a[i][c];
      b[j] += alpha * b[i];
    }
    a[i][i] = -d;
  }
  for (int i = m - 1; i >= 0; --i) {
    double s = b[i];
    for (int c = i + 1; c < m; ++c) s -= a[i][c] * b[c];
    b[i] = s * a[i][i];
  }
}

}  // namespace

std::array<float, 2> official_scale(int raw_width, int raw_height, int net_width,
                                    int net_height) {
  const double w = raw_width, h = raw_height;
  double w_pad, h_pad;
  if (w / net_width < h / net_height) {
    w_pad = h / net_height * net_width;
    h_pad = h;
  } else {
    w_pad = w;
    h_pad = w / net_width * net_height;
  }
  return {static_cast<float>(w_pad / 200.0), static_cast<float>(h_pad / 200.0)};
}

Affine2x3 official_affine(const std::array<double, 2>& center, const std::array<float, 2>& scale,
                          int net_width, int net_height) {
  // numpy semantics of get_affine_transform: scale_tmp is float32, points are float32 arrays.
  const float src_w = scale[0] * 200.0f;
  const float src_h = scale[1] * 200.0f;
  const double dst_w = net_width, dst_h = net_height;
  double src_dir[2], dst_dir[2];
  if (src_w >= src_h) {
    src_dir[0] = 0;
    src_dir[1] = static_cast<double>(src_w * -0.5f);
    dst_dir[0] = 0;
    dst_dir[1] = static_cast<float>(dst_w * -0.5);
  } else {
    src_dir[0] = static_cast<double>(src_h * -0.5f);
    src_dir[1] = 0;
    dst_dir[0] = static_cast<float>(dst_h * -0.5);
    dst_dir[1] = 0;
  }
  float src[3][2], dst[3][2];
  src[0][0] = static_cast<float>(center[0]);
  src[0][1] = static_cast<float>(center[1]);
  src[1][0] = static_cast<float>(center[0] + src_dir[0]);
  src[1][1] = static_cast<float>(center[1] + src_dir[1]);
  dst[0][0] = static_cast<float>(dst_w * 0.5);
  dst[0][1] = static_cast<float>(dst_h * 0.5);
  dst[1][0] = static_cast<float>(dst_w * 0.5 + dst_dir[0]);
  dst[1][1] = static_cast<float>(dst_h * 0.5 + dst_dir[1]);
  auto third = [](const float a[2], const float b[2], float out[2]) {
    const float dx = a[0] - b[0], dy = a[1] - b[1];
    out[0] = b[0] + -dy;
    out[1] = b[1] + dx;
  };
  third(src[0], src[1], src[2]);
  third(dst[0], dst[1], dst[2]);

  double a[6][6] = {};
  double b[6];
  for (int i = 0; i < 3; ++i) {
    a[2 * i][0] = a[2 * i + 1][3] = src[i][0];
    a[2 * i][1] = a[2 * i + 1][4] = src[i][1];
    a[2 * i][2] = a[2 * i + 1][5] = 1;
    b[2 * i] = dst[i][0];
    b[2 * i + 1] = dst[i][1];
  }
  lu_solve(a, b);
  return {b[0], b[1], b[2], b[3], b[4], b[5]};
}

Affine2x3 official_affine(int raw_width, int raw_height, int net_width, int net_height) {
  return official_affine({raw_width / 2.0, raw_height / 2.0},
                         official_scale(raw_width, raw_height, net_width, net_height), net_width,
                         net_height);
}

}  // namespace mvpd::inference
