// The steps after the network (peak_triangulation.hpp, suppress_duplicates in pipeline.hpp) on
// exact Gaussian heatmaps drawn through a five-camera ring with lens distortion, so that every
// expected point is known.
#include "mvpd/inference/peak_triangulation.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "mvpd/inference/pipeline.hpp"

namespace mvpd::inference {
namespace {

constexpr int kH = 48, kW = 64;                 // heatmap size of a 256 x 192 input
constexpr double kHeatPerInput = 64.0 / 256.0;  // heatmap pixels per input pixel

// Camera `i` of five on a 4.5 m circle, 1.5 m up, looking at (0, 0, 1000), 640 x 480, with a
// little radial and tangential distortion.
ViewInput ring_view(int i) {
  const double a = 2 * M_PI * i / 5;
  const std::array<double, 3> c{4500 * std::cos(a), 4500 * std::sin(a), 1500};
  const std::array<double, 3> target{0, 0, 1000};
  std::array<double, 3> z{target[0] - c[0], target[1] - c[1], target[2] - c[2]};
  const double zn = std::sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
  for (auto& v : z) v /= zn;
  // x = z cross up (world z up), y = z cross x: image y points down.
  std::array<double, 3> x{z[1] * 1 - z[2] * 0, z[2] * 0 - z[0] * 1, 0};
  const double xn = std::sqrt(x[0] * x[0] + x[1] * x[1]);
  for (auto& v : x) v /= xn;
  const std::array<double, 3> y{z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2],
                                z[0] * x[1] - z[1] * x[0]};
  ViewInput v;
  v.camera.R = {x, y, z};
  v.camera.T = c;
  v.camera.fx = v.camera.fy = 600;
  v.camera.cx = 320;
  v.camera.cy = 240;
  v.camera.k = {-0.05, 0.01, 0};
  v.camera.p = {0.001, -0.001};
  v.camera.width = 640;
  v.camera.height = 480;
  v.affine = official_affine(640, 480, 256, 192);
  return v;
}

std::vector<ViewInput> ring() {
  std::vector<ViewInput> views;
  for (int i = 0; i < 5; ++i) views.push_back(ring_view(i));
  return views;
}

// Joints of a standing person near the centre (mm).
std::vector<std::array<double, 3>> person(double dx = 0) {
  std::vector<std::array<double, 3>> j;
  for (int k = 0; k < 15; ++k)
    j.push_back({dx + 120.0 * std::cos(k), 150.0 * std::sin(2.0 * k), 200.0 + 100.0 * k});
  return j;
}

// Per view [J, h, w] Gaussians (sigma 2 heatmap pixels, peak 1) at the joints' projections.
std::vector<std::vector<float>> heatmaps(const std::vector<ViewInput>& views,
                                         const std::vector<std::array<double, 3>>& joints) {
  std::vector<std::vector<float>> maps;
  for (const auto& v : views) {
    std::vector<float> m(joints.size() * kH * kW, 0.0f);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const auto p = heat_projection(joints[j], v, kHeatPerInput);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          m[(j * kH + y) * kW + x] = static_cast<float>(
              std::exp(-((x - p[0]) * (x - p[0]) + (y - p[1]) * (y - p[1])) / 8.0));
    }
    maps.push_back(std::move(m));
  }
  return maps;
}

std::vector<const float*> pointers(const std::vector<std::vector<float>>& maps) {
  std::vector<const float*> p;
  for (const auto& m : maps) p.push_back(m.data());
  return p;
}

double distance(const float* p, const std::array<double, 3>& q) {
  return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                   (p[2] - q[2]) * (p[2] - q[2]));
}

std::vector<float> offset_joints(const std::vector<std::array<double, 3>>& joints, double mm) {
  std::vector<float> xyz;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const double a = 0.7 * static_cast<double>(j);  // a different direction per joint
    xyz.push_back(static_cast<float>(joints[j][0] + mm * std::cos(a) * 0.8));
    xyz.push_back(static_cast<float>(joints[j][1] + mm * std::sin(a) * 0.8));
    xyz.push_back(static_cast<float>(joints[j][2] + mm * 0.6));
  }
  return xyz;
}

HeatmapRefinement on() {
  HeatmapRefinement o;
  o.enabled = true;
  return o;
}

// Catches a peak taken back to the wrong ray (the crop's inverse affine, the distortion
// inverted) or a consensus that lets one wrong view pull the point: four exact views and one
// whose peak is 6 heatmap pixels off give the joint within a few mm, without that view.
TEST(PeakTriangulation, ConsensusDropsTheViewThatDisagrees) {
  const auto views = ring();
  const std::array<double, 3> X{150, -80, 1200};
  std::vector<PeakRay> rays;
  for (std::size_t v = 0; v < views.size(); ++v) {
    auto peak = heat_projection(X, views[v], kHeatPerInput);
    if (v == 2) peak[0] += 6;
    PeakRay r;
    ASSERT_TRUE(peak_ray(peak, v, views[v], 1.0 / kHeatPerInput, r));
    rays.push_back(r);
  }
  RayConsensus c;
  ASSERT_TRUE(consensus_point(rays, views, kHeatPerInput, 1.5, c));
  EXPECT_EQ(c.mask, 0b11011u);
  EXPECT_EQ(c.inliers, 4);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c.point[k], X[k], 2.0) << k;
  std::array<double, 3> all;
  ASSERT_TRUE(rays_point(rays, 0b11111u, views, all));
  const double off = std::hypot(all[0] - X[0], all[1] - X[1], all[2] - X[2]);
  EXPECT_GT(off, 30.0) << "the wrong view should pull the all-views point: the test is weak";
}

// Catches a refinement that does not move joints onto their heatmap peaks (a wrong projection
// of the network's joint, a window searched around the wrong place, quarter-pixel steps the
// wrong way): joints 90 mm off come back within 35 mm of the truth (a quarter heatmap pixel is
// ~22 mm at the ring's 4.5 m), every one moved.
TEST(PeakTriangulation, RefinementMovesJointsOntoTheirPeaks) {
  const auto views = ring();
  const auto truth = person();
  const auto maps = heatmaps(views, truth);
  auto xyz = offset_joints(truth, 90);
  for (std::size_t j = 0; j < truth.size(); ++j) ASSERT_GT(distance(&xyz[3 * j], truth[j]), 80);
  const int moved =
      refine_joints(xyz.data(), 15, pointers(maps), kH, kW, views, kHeatPerInput, on());
  EXPECT_EQ(moved, 15);
  for (std::size_t j = 0; j < truth.size(); ++j)
    EXPECT_LT(distance(&xyz[3 * j], truth[j]), 35.0) << "joint " << j;
}

// Catches a refinement that moves joints on too little evidence: with two views absent and a
// third that does not see the joints (its heatmaps flat below min_peak) only two views remain,
// fewer than min_views, and the network's joints stay exactly as they were.
TEST(PeakTriangulation, TooFewSeeingViewsLeaveTheJointsAlone) {
  const auto views = ring();
  const auto truth = person();
  auto maps = heatmaps(views, truth);
  for (auto& v : maps[3]) v *= 0.1f;  // peak 0.1 < min_peak 0.2
  auto ptrs = pointers(maps);
  ptrs[0] = nullptr;
  ptrs[1] = nullptr;
  auto xyz = offset_joints(truth, 90);
  const auto before = xyz;
  EXPECT_EQ(refine_joints(xyz.data(), 15, ptrs, kH, kW, views, kHeatPerInput, on()), 0);
  EXPECT_EQ(xyz, before);
  // With min_views 2 the same two views move them.
  auto two = on();
  two.min_views = 2;
  EXPECT_EQ(refine_joints(xyz.data(), 15, ptrs, kH, kW, views, kHeatPerInput, two), 15);
}

// Catches a refinement that takes a point however far it is from the network's joint (a peak
// of someone else's joint in a wide window): beyond max_shift_mm the joint stays.
TEST(PeakTriangulation, PointsBeyondTheShiftLimitAreNotTaken) {
  const auto views = ring();
  const auto truth = person();
  const auto maps = heatmaps(views, truth);
  auto wide = on();
  wide.search_px = 12;
  wide.retry_search_px = 0;
  auto xyz = offset_joints(truth, 400);
  const auto before = xyz;
  EXPECT_EQ(refine_joints(xyz.data(), 15, pointers(maps), kH, kW, views, kHeatPerInput, wide), 0);
  EXPECT_EQ(xyz, before);
  wide.max_shift_mm = 1000;
  EXPECT_EQ(refine_joints(xyz.data(), 15, pointers(maps), kH, kW, views, kHeatPerInput, wide), 15);
  for (std::size_t j = 0; j < truth.size(); ++j)
    EXPECT_LT(distance(&xyz[3 * j], truth[j]), 35.0) << "joint " << j;
}

// Catches a second try that is not made, or made with the first window: joints 280 mm off,
// where the first window (2 pixels) holds only the flanks of their peaks (below a min_peak of
// 0.8), are moved onto the truth by the retry's 3 pixels, and only by it.
TEST(PeakTriangulation, RetryReachesJointsFartherOff) {
  const auto views = ring();
  const auto truth = person();
  const auto maps = heatmaps(views, truth);
  auto o = on();
  o.min_peak = 0.8f;
  o.retry_search_px = 0;
  auto xyz = offset_joints(truth, 280);
  const int first_only =
      refine_joints(xyz.data(), 15, pointers(maps), kH, kW, views, kHeatPerInput, o);
  xyz = offset_joints(truth, 280);
  o.retry_search_px = 3;
  const int with_retry =
      refine_joints(xyz.data(), 15, pointers(maps), kH, kW, views, kHeatPerInput, o);
  EXPECT_LT(first_only, 8) << "the first window reaches the peaks: the test is weak";
  EXPECT_EQ(with_retry, 15);
  for (std::size_t j = 0; j < truth.size(); ++j)
    EXPECT_LT(distance(&xyz[3 * j], truth[j]), 35.0) << "joint " << j;
}

PoseBatch batch_of(const std::vector<std::pair<float, std::vector<float>>>& persons) {
  PoseBatch b;
  b.clear(15);
  const std::vector<float> conf(15, 0.5f);
  int q = 0;
  for (const auto& [score, xyz] : persons) b.add(q++, score, xyz.data(), conf.data());
  return b;
}

// Catches a suppression that drops a second person, keeps the lower-scored copy, reorders the
// survivors, or ignores its joint fraction: a copy of person A with 10 of 15 joints within
// 50 mm goes (A scores higher even though it comes later), B 800 mm away stays; at a fraction
// of 0.9 the copy is a person of its own.
TEST(DuplicateSuppression, DropsTheLowerScoredCopyOnly) {
  const auto a = offset_joints(person(), 0);
  auto copy = a;
  for (int j = 0; j < 15; ++j) {
    const float shift = j < 10 ? 20.0f : 300.0f;
    copy[3 * j] += shift;
  }
  const auto b = offset_joints(person(800), 0);
  DuplicateSuppression o;
  o.enabled = true;
  std::vector<int> scratch;
  auto persons = batch_of({{0.4f, copy}, {0.3f, b}, {0.5f, a}});
  EXPECT_EQ(suppress_duplicates(persons, o, scratch), 1);
  ASSERT_EQ(persons.size(), 2);
  EXPECT_EQ(persons.query(0), 1);
  EXPECT_EQ(persons.query(1), 2);
  EXPECT_FLOAT_EQ(persons.score(1), 0.5f);
  EXPECT_EQ(std::vector<float>(persons.joints_mm(1), persons.joints_mm(1) + 45), a);
  EXPECT_EQ(std::vector<float>(persons.joints_mm(0), persons.joints_mm(0) + 45), b);

  o.joint_fraction = 0.9;
  persons = batch_of({{0.4f, copy}, {0.3f, b}, {0.5f, a}});
  EXPECT_EQ(suppress_duplicates(persons, o, scratch), 0);
  EXPECT_EQ(persons.size(), 3);
}

}  // namespace
}  // namespace mvpd::inference
