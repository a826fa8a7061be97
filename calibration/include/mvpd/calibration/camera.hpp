// The one camera model of mvpd: pinhole intrinsics K, OpenCV/Panoptic distortion (k1 k2 p1 p2 k3),
// extrinsics world->camera (x_cam = R * X + t), image size. Lengths are millimetres in the rig's
// world frame (z up for MvP models), which is what MvP computes in.
//
// All functions are pure, thread-safe and never block.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace mvpd::calib {

using Vec2 = std::array<double, 2>;
using Vec3 = std::array<double, 3>;
using Mat3 = std::array<std::array<double, 3>, 3>;  // row-major: m[row][col]

struct Camera {
  std::string name;
  int width = 0;  // raw image size in pixels
  int height = 0;
  Mat3 K{};                      // [[fx, s, cx], [0, fy, cy], [0, 0, 1]]
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3
  Mat3 R{};                      // world -> camera rotation
  Vec3 t{};                      // world -> camera translation, mm

  double fx() const { return K[0][0]; }
  double fy() const { return K[1][1]; }
  double cx() const { return K[0][2]; }
  double cy() const { return K[1][2]; }

  // Camera centre in world coordinates (mm): -R^T t.
  Vec3 center() const;
  // Unit viewing direction (optical axis, +z of the camera) in world coordinates.
  Vec3 viewing_direction() const;
};

// MvP's projection (lib/utils/cameras.py project_point_radial): x_c = R (X - C) with C the centre,
// perspective divide by (z_c + 1e-5) with no check for points behind the camera, then the
// OpenCV radial + tangential model. `world` and `pixels` are packed xyz / uv arrays of n points.
void project_points(const Camera& camera, const double* world, std::size_t n, double* pixels);
Vec2 project_point(const Camera& camera, const Vec3& world);

// Inverse of the distortion model by fixed-point iteration (as cv::undistortPoints does):
// returns normalised image coordinates (x, y) with z = 1 in the camera frame.
void undistort_points(const Camera& camera, const double* pixels, std::size_t n,
                      double* normalized);

// Unit direction, in world coordinates, of the ray through each pixel (distortion removed).
void pixel_rays(const Camera& camera, const double* pixels, std::size_t n, double* directions);

// Small dense helpers shared by importers and tests.
Mat3 transpose(const Mat3& m);
Mat3 multiply(const Mat3& a, const Mat3& b);
Vec3 multiply(const Mat3& m, const Vec3& v);
double determinant(const Mat3& m);

}  // namespace mvpd::calib
