// Camera model: projection, undistortion, rays.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mvpd/calibration/camera.hpp"

namespace mvpd::calib {
namespace {

Camera make_camera(double k1, double k2, double p1, double p2, double k3) {
  Camera c;
  c.name = "test";
  c.width = 1920;
  c.height = 1080;
  c.K = {{{1500, 0, 960}, {0, 1490, 540}, {0, 0, 1}}};
  c.dist = {k1, k2, p1, p2, k3};
  // Looking along world +y from (0, -4000, 1500): camera x = world x, camera y = world -z.
  c.R = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};
  const Vec3 center{0, -4000, 1500};
  const Vec3 rc = multiply(c.R, center);
  c.t = {-rc[0], -rc[1], -rc[2]};
  return c;
}

// Catches a sign or order error in the centre / extrinsics convention (x_cam = R X + t).
TEST(Camera, CenterIsMinusRTransposeT) {
  const Camera c = make_camera(0, 0, 0, 0, 0);
  const Vec3 center = c.center();
  EXPECT_NEAR(center[0], 0, 1e-9);
  EXPECT_NEAR(center[1], -4000, 1e-9);
  EXPECT_NEAR(center[2], 1500, 1e-9);
  const Vec3 d = c.viewing_direction();
  EXPECT_NEAR(d[1], 1.0, 1e-12);
}

// Catches a broken pinhole: a point on the optical axis must land on the principal point.
TEST(Camera, OpticalAxisProjectsToPrincipalPoint) {
  const Camera c = make_camera(-0.2, 0.05, 0.001, -0.002, 0.01);
  const Vec2 uv = project_point(c, {0, 1000, 1500});
  EXPECT_NEAR(uv[0], 960, 1e-6);
  EXPECT_NEAR(uv[1], 540, 1e-6);
}

// Catches swapped p1/p2 or a wrong radial polynomial: compare to the OpenCV model written out.
TEST(Camera, DistortionMatchesOpenCvModel) {
  const double k1 = -0.21, k2 = 0.07, p1 = 0.0013, p2 = -0.0021, k3 = -0.004;
  const Camera c = make_camera(k1, k2, p1, p2, k3);
  const Vec3 X{700, 2000, 900};  // camera frame: x = 700, y = 600, z = 6000
  const double x = 700.0 / 6000.0, y = 600.0 / 6000.0, r2 = x * x + y * y;
  const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  const Vec2 uv = project_point(c, X);
  EXPECT_NEAR(uv[0], 1500 * xd + 960, 1e-6);
  EXPECT_NEAR(uv[1], 1490 * yd + 540, 1e-6);
}

struct DistortionCase {
  const char* name;
  std::array<double, 5> dist;
};

class RoundTrip : public ::testing::TestWithParam<DistortionCase> {};

// Property: project then unproject returns the original ray, for random points in front of
// the camera over the whole image; catches a non-converging or wrong undistortion.
TEST_P(RoundTrip, ProjectThenRayRecoversDirection) {
  const auto& d = GetParam().dist;
  const Camera c = make_camera(d[0], d[1], d[2], d[3], d[4]);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ux(-0.55, 0.55), uy(-0.32, 0.32), uz(1000, 9000);
  const Vec3 center = c.center();
  const Mat3 Rt = transpose(c.R);
  for (int i = 0; i < 500; ++i) {
    const double z = uz(rng);
    const Vec3 cam_pt{ux(rng) * z, uy(rng) * z, z};
    const Vec3 w0 = multiply(Rt, cam_pt);
    const Vec3 world{w0[0] + center[0], w0[1] + center[1], w0[2] + center[2]};
    double uv[2];
    project_points(c, world.data(), 1, uv);
    double dir[3];
    pixel_rays(c, uv, 1, dir);
    const double n =
        std::sqrt(cam_pt[0] * cam_pt[0] + cam_pt[1] * cam_pt[1] + cam_pt[2] * cam_pt[2]);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(dir[k], w0[k] / n, 1e-7) << GetParam().name << " point " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Lenses, RoundTrip,
                         ::testing::Values(DistortionCase{"pinhole", {0, 0, 0, 0, 0}},
                                           DistortionCase{"barrel", {-0.25, 0.08, 0, 0, -0.01}},
                                           DistortionCase{"pincushion", {0.12, 0.01, 0, 0, 0}},
                                           DistortionCase{"tangential",
                                                          {-0.1, 0.02, 0.002, -0.003, 0}}),
                         [](const auto& info) { return std::string(info.param.name); });

// Catches a vectorised path that differs from the single-point one (stride bugs).
TEST(Camera, VectorisedProjectionMatchesSinglePoint) {
  const Camera c = make_camera(-0.2, 0.05, 0.001, -0.002, 0.01);
  std::vector<double> pts;
  for (int i = 0; i < 150; ++i) {
    pts.insert(pts.end(), {-800.0 + 10 * i, 1000.0 + 5 * i, 200.0 + 7 * i});
  }
  std::vector<double> uv(300);
  project_points(c, pts.data(), 150, uv.data());
  for (int i = 0; i < 150; ++i) {
    const Vec2 one = project_point(c, {pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]});
    EXPECT_EQ(one[0], uv[2 * i]);
    EXPECT_EQ(one[1], uv[2 * i + 1]);
  }
}

}  // namespace
}  // namespace mvpd::calib
