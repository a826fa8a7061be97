#include "mvpd/calibration/camera.hpp"

#include <cmath>

namespace mvpd::calib {

Mat3 transpose(const Mat3& m) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = m[j][i];
  return r;
}

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i][j] += a[i][k] * b[k][j];
  return r;
}

Vec3 multiply(const Mat3& m, const Vec3& v) {
  Vec3 r{};
  for (int i = 0; i < 3; ++i) r[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
  return r;
}

double determinant(const Mat3& m) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

Vec3 Camera::center() const {
  // -R^T t, written as MvP's Panoptic loader computes it (np.dot(R.T, t), negated).
  const Vec3 rt = multiply(transpose(R), t);
  return {-rt[0], -rt[1], -rt[2]};
}

Vec3 Camera::viewing_direction() const {
  return {R[2][0], R[2][1], R[2][2]};
}

namespace {

// Applies the OpenCV / Panoptic distortion to normalised coordinates, in MvP's arrangement of the
// terms so that results agree with the reference to the last bits that matter.
inline void distort(const std::array<double, 5>& d, double x, double y, double& xd, double& yd) {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  const double tan = p1 * y + p2 * x;
  xd = x * (radial + 2.0 * tan) + p2 * r2;
  yd = y * (radial + 2.0 * tan) + p1 * r2;
}

}  // namespace

void project_points(const Camera& camera, const double* world, std::size_t n, double* pixels) {
  const Vec3 c = camera.center();
  const Mat3& R = camera.R;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = world[3 * i] - c[0], dy = world[3 * i + 1] - c[1],
                 dz = world[3 * i + 2] - c[2];
    const double xc = R[0][0] * dx + R[0][1] * dy + R[0][2] * dz;
    const double yc = R[1][0] * dx + R[1][1] * dy + R[1][2] * dz;
    const double zc = R[2][0] * dx + R[2][1] * dy + R[2][2] * dz;
    // MvP divides by z + 1e-5 and does not reject points behind the camera; callers that need
    // visibility test the pixel against the image (as MvP's bounding mask does).
    const double x = xc / (zc + 1e-5), y = yc / (zc + 1e-5);
    double xd, yd;
    distort(camera.dist, x, y, xd, yd);
    pixels[2 * i] = camera.K[0][0] * xd + camera.K[0][1] * yd + camera.K[0][2];
    pixels[2 * i + 1] = camera.K[1][1] * yd + camera.K[1][2];
  }
}

Vec2 project_point(const Camera& camera, const Vec3& world) {
  Vec2 uv;
  project_points(camera, world.data(), 1, uv.data());
  return uv;
}

void undistort_points(const Camera& camera, const double* pixels, std::size_t n,
                      double* normalized) {
  const double fx = camera.fx(), fy = camera.fy(), cx = camera.cx(), cy = camera.cy();
  const double skew = camera.K[0][1];
  for (std::size_t i = 0; i < n; ++i) {
    const double yd = (pixels[2 * i + 1] - cy) / fy;
    const double xd = (pixels[2 * i] - cx - skew * yd) / fx;
    // Newton iteration on the 2x2 distortion map; converges in a few steps for any physically
    // plausible lens, unlike the plain fixed point which stalls for strong barrel distortion.
    double x = xd, y = yd;
    for (int it = 0; it < 30; ++it) {
      const std::array<double, 5>& d = camera.dist;
      double fxv, fyv;
      distort(d, x, y, fxv, fyv);
      const double ex = fxv - xd, ey = fyv - yd;
      if (std::abs(ex) < 1e-15 && std::abs(ey) < 1e-15) break;
      const double h = 1e-7;
      double ax, ay, bx, by;
      distort(d, x + h, y, ax, ay);
      distort(d, x, y + h, bx, by);
      const double j00 = (ax - fxv) / h, j10 = (ay - fyv) / h;
      const double j01 = (bx - fxv) / h, j11 = (by - fyv) / h;
      const double det = j00 * j11 - j01 * j10;
      if (std::abs(det) < 1e-300) break;
      x -= (j11 * ex - j01 * ey) / det;
      y -= (-j10 * ex + j00 * ey) / det;
    }
    normalized[2 * i] = x;
    normalized[2 * i + 1] = y;
  }
}

void pixel_rays(const Camera& camera, const double* pixels, std::size_t n, double* directions) {
  const Mat3 Rt = transpose(camera.R);
  for (std::size_t i = 0; i < n; ++i) {
    double xy[2];
    undistort_points(camera, pixels + 2 * i, 1, xy);
    const Vec3 d = multiply(Rt, Vec3{xy[0], xy[1], 1.0});
    const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int k = 0; k < 3; ++k) directions[3 * i + k] = d[k] / norm;
  }
}

}  // namespace mvpd::calib
