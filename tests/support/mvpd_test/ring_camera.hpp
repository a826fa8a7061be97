// A camera of a ring around the capture volume, for tests and benchmarks that need a plausible
// rig without a rig file (capture's synthetic rigs, the appearance benchmark).
#pragma once

#include <cmath>
#include <string>

#include "mvpd/calibration/camera.hpp"

namespace mvpd_test {

// Camera i of n on a 4.5 m circle, 2.2 m up, looking at (0, 0, 1 m), world z up; image w x h,
// focal length 0.875 w, no distortion.
inline mvpd::calib::Camera ring_camera(int i, int n, int w, int h) {
  const double a = 2 * M_PI * i / n + 0.3;
  const double C[3] = {4500 * std::cos(a), 4500 * std::sin(a), 2200};
  double f[3] = {-C[0], -C[1], 1000 - C[2]};
  double nf = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (double& v : f) v /= nf;
  double r[3] = {f[1], -f[0], 0};  // f x up
  double nr = std::sqrt(r[0] * r[0] + r[1] * r[1]);
  for (double& v : r) v /= nr;
  double d[3] = {f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0]};
  mvpd::calib::Camera cam;
  cam.name = "cam" + std::to_string(i);
  cam.width = w;
  cam.height = h;
  const double fx = 0.875 * w;
  cam.K = {{{fx, 0, w / 2.0}, {0, fx, h / 2.0}, {0, 0, 1}}};
  cam.R = {{{r[0], r[1], r[2]}, {d[0], d[1], d[2]}, {f[0], f[1], f[2]}}};
  for (int k = 0; k < 3; ++k)
    cam.t[k] = -(cam.R[k][0] * C[0] + cam.R[k][1] * C[1] + cam.R[k][2] * C[2]);
  return cam;
}

}  // namespace mvpd_test
