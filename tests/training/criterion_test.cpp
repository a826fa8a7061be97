// The authors' focal loss, matching cost and set criterion against hand-computed values
// (numbers from the formulas of lib/models/multi_view_pose_transformer.py and matcher.py,
// evaluated in double precision by hand/python).
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "mvpd/training/criterion.hpp"
#include "mvpd/transport/types.hpp"

namespace inf = mvpd::inference;
namespace tr = mvpd::training;

namespace {

inf::ModelConfig space_config() {
  inf::ModelConfig m;
  m.space_size = {8000, 8000, 2000};
  m.space_center = {0, 0, 1000};
  return m;
}

}  // namespace

// Catches a wrong modulating factor, alpha weighting or reduction (mean over queries, sum, / n).
TEST(Criterion, FocalLossHandValues) {
  // Element (x=0, t=0): 0.75 * 0.25 * ln 2; element (x=ln 3, t=1): 0.25 * 0.0625 * -ln 0.75.
  auto logits = at::tensor({0.0f, static_cast<float>(std::log(3.0))}).view({1, 1, 2});
  auto targets = at::tensor({0.0f, 1.0f}).view({1, 1, 2});
  EXPECT_NEAR(tr::sigmoid_focal_loss(logits, targets, 1, 0.25, 2).item<double>(),
              0.13446012873704882, 1e-6);
  EXPECT_NEAR(tr::sigmoid_focal_loss(logits, targets, 2, 0.25, 2).item<double>(),
              0.13446012873704882 / 2, 1e-6);
  // Two queries: .mean(1) averages over them.
  auto l2 =
      at::tensor({0.0f, static_cast<float>(std::log(3.0)), 0.0f, static_cast<float>(std::log(3.0))})
          .view({1, 2, 2});
  auto t2 = at::tensor({0.0f, 1.0f, 0.0f, 1.0f}).view({1, 2, 2});
  EXPECT_NEAR(tr::sigmoid_focal_loss(l2, t2, 1, 0.25, 2).item<double>(), 0.13446012873704882, 1e-6);
}

// Catches a wrong class-cost sign/column, a missing 0.01 mm scale ('abs') or the wrong space in
// 'norm' — the two modes pick different predictions here.
TEST(Criterion, MatchingCostHandValues) {
  const auto model = space_config();
  // Prediction 0: logit 0 (p = 0.5) at the gt; prediction 1: logit ln 3 (p = 0.75), 100 mm off.
  auto logits = at::tensor({0.0f, 0.0f, 0.0f, static_cast<float>(std::log(3.0))}).view({2, 2});
  auto poses = at::tensor({0.5f, 0.5f, 0.5f, 0.5125f, 0.5f, 0.5f}).view({2, 1, 3});
  auto gt = at::tensor({0.0f, 0.0f, 1000.0f}).view({1, 1, 3});
  tr::LossConfig abs;
  abs.abs_match = true;
  auto c = tr::matching_cost(logits, poses, gt, model, abs);
  ASSERT_EQ(c.sizes(), (at::IntArrayRef{2, 1}));
  EXPECT_NEAR(c[0][0].item<double>(), -0.17328679013998632, 1e-5);
  EXPECT_NEAR(c[1][0].item<double>(), 3.8393042309025427, 1e-4);
  EXPECT_EQ(tr::match(logits, poses, gt, model, abs),
            (std::vector<std::pair<int64_t, int64_t>>{{0, 0}}));
  tr::LossConfig norm;
  norm.abs_match = false;
  auto n = tr::matching_cost(logits, poses, gt, model, norm);
  EXPECT_NEAR(n[0][0].item<double>(), -0.17328679013998632, 1e-5);
  EXPECT_NEAR(n[1][0].item<double>(), -1.098195769097457, 1e-5);
  EXPECT_EQ(tr::match(logits, poses, gt, model, norm),
            (std::vector<std::pair<int64_t, int64_t>>{{1, 0}}));
}

// Catches a peak search that takes another person's same joint, measures from the rounded
// instead of the exact position, counts joints outside the map, or mixes up joint channels.
TEST(Criterion, HeatmapPeakErrorsHandValues) {
  const int64_t J = 2, h = 20, w = 30;
  auto heat = at::zeros({J, h, w});
  heat[0][5][7] = 1.0f;    // joint 0: peak 3 right, 4 down of person 0's (4, 1)
  heat[0][1][25] = 5.0f;   // a stronger joint-0 peak near person 1, outside person 0's window
  heat[1][12][20] = 1.0f;  // joint 1: exactly at person 0's joint 1
  // Person 0: joint 0 at (4.0, 1.0), joint 1 at (20.0, 12.0); person 1: joint 0 at (25.4, 1.0),
  // joint 1 outside the map (x = -1).
  auto x = at::tensor({4.0f, 20.0f, 25.4f, -1.0f}).view({2, J});
  auto y = at::tensor({1.0f, 12.0f, 1.0f, 3.0f}).view({2, J});
  tr::HeatmapPeakErrors e;
  tr::add_heatmap_peak_errors(heat, x, y, /*search=*/8, /*hit_radius=*/1.0, /*scale=*/1.0,
                              /*input_scale=*/1.0, /*mirror=*/{}, e);
  ASSERT_EQ(e.error_sum.size(), 2u);
  EXPECT_EQ(e.count, (std::vector<int64_t>{2, 1}));
  EXPECT_NEAR(e.error_sum[0], 5.0 + 0.4, 1e-5);  // 3-4-5 for person 0, 0.4 for person 1
  EXPECT_NEAR(e.error_sum[1], 0.0, 1e-6);
  EXPECT_EQ(e.hits, (std::vector<int64_t>{1, 1}));
  // A second view adds to the same sums, in its own scale (the hit radius stays in heatmap
  // pixels).
  tr::add_heatmap_peak_errors(heat, x, y, 8, 1.0, /*scale=*/10.0, /*input_scale=*/1.0, {}, e);
  EXPECT_EQ(e.count, (std::vector<int64_t>{4, 2}));
  EXPECT_NEAR(e.error_sum[0], 5.4 + 54.0, 1e-4);
  EXPECT_EQ(e.hits, (std::vector<int64_t>{2, 2}));
  // Without a mirror nothing is swapped and every error is same-side, at the input size.
  EXPECT_EQ(e.swapped, (std::vector<int64_t>{0, 0}));
  EXPECT_NEAR(e.same_side_error_sum[0], 2 * 5.4, 1e-4);
  EXPECT_NEAR(e.swapped_error_sum[0], 0.0, 1e-9);
}

// A peak on the same person's mirror joint counts as swapped, with its error (to the joint
// itself) in the swapped sum and at the input size. Catches a swap test against another
// person's mirror joint, one that counts a mirror outside the map, a swap given to a joint
// without a mirror, and errors scaled by the raw-image instead of the input scale.
TEST(Criterion, HeatmapPeakOnMirrorJointIsSwapped) {
  const int64_t J = 3, h = 30, w = 30;
  const std::vector<int> mirror = {-1, 2, 1};  // joint 0 unpaired, 1 <-> 2 (left, right)
  auto heat = at::zeros({J, h, w});
  heat[0][10][11] = 1.0f;  // joint 0: 1 px off, and on person 0's joint 1: no mirror, no swap
  heat[1][10][14] = 1.0f;  // joint 1: on person 0's joint 2 (swapped), 3 px off person 2's
  heat[1][29][29] = 0.5f;  // joint 1 of person 1, beside its mirror outside the map
  heat[2][10][14] = 1.0f;  // joint 2 of person 0, exact
  heat[2][25][25] = 1.0f;  // joint 2 of person 2, exact
  // Person 0: (10, 10), (10, 10), (14, 10). Person 1: joint 0 outside, (24, 25), joint 2 just
  // outside at (29.4, 29.2). Person 2: joint 0 outside, (17, 10), (25, 25).
  auto x = at::tensor({10.0f, 10.0f, 14.0f, -5.0f, 24.0f, 29.4f, -5.0f, 17.0f, 25.0f}).view({3, J});
  auto y = at::tensor({10.0f, 10.0f, 10.0f, 0.0f, 25.0f, 29.2f, 0.0f, 10.0f, 25.0f}).view({3, J});
  tr::HeatmapPeakErrors e;
  tr::add_heatmap_peak_errors(heat, x, y, /*search=*/5, /*hit_radius=*/1.0, /*scale=*/10.0,
                              /*input_scale=*/4.0, mirror, e);
  const double p1 = std::hypot(5.0, 4.0);  // person 1's joint 1 to its peak (29, 29)
  EXPECT_EQ(e.count, (std::vector<int64_t>{1, 3, 2}));
  EXPECT_EQ(e.swapped, (std::vector<int64_t>{0, 1, 0}));
  EXPECT_NEAR(e.swapped_error_sum[1], 4.0 * 4.0, 1e-5);           // person 0: 4 heatmap px
  EXPECT_NEAR(e.same_side_error_sum[1], (p1 + 3.0) * 4.0, 1e-4);  // persons 1 and 2
  EXPECT_NEAR(e.same_side_error_sum[0], 1.0 * 4.0, 1e-5);
  EXPECT_NEAR(e.same_side_error_sum[2], 0.0, 1e-6);
  EXPECT_NEAR(e.swapped_error_sum[0] + e.swapped_error_sum[2], 0.0, 1e-9);
  EXPECT_NEAR(e.error_sum[1], (4.0 + p1 + 3.0) * 10.0, 1e-3);  // raw pixels as before
  // A mirror table of the wrong size is no mirror, not an out-of-range read.
  tr::HeatmapPeakErrors none;
  tr::add_heatmap_peak_errors(heat, x, y, 5, 1.0, 10.0, 4.0, {2, 1}, none);
  EXPECT_EQ(none.swapped, (std::vector<int64_t>{0, 0, 0}));
}

// The median comes from the histogram at the input size: per joint, over all joints, and an
// error past the histogram's end reads as its end. Catches a mean passed off as the median, a
// histogram binned in heatmap or raw pixels, joints mixed up, and an overflow dropped.
TEST(Criterion, HeatmapPeakMedianFromHistogram) {
  using E = tr::HeatmapPeakErrors;
  const int64_t J = 2, h = 40, w = 40;
  auto heat = at::zeros({J, h, w});
  tr::HeatmapPeakErrors e;
  EXPECT_EQ(tr::heatmap_peak_median_px(e, -1), 0.0);  // nothing counted yet
  // Joint 0 of five people, one per view: errors 0, 1, 2, 3 and 10 heatmap px; joint 1 of
  // each person always 0 px.
  for (int d : {0, 1, 2, 3, 10}) {
    heat.zero_();
    heat[0][20][10 + d] = 1.0f;
    heat[1][5][5] = 1.0f;
    auto x = at::tensor({10.0f, 5.0f}).view({1, J});
    auto y = at::tensor({20.0f, 5.0f}).view({1, J});
    tr::add_heatmap_peak_errors(heat, x, y, /*search=*/12, 1.0, /*scale=*/1.0,
                                /*input_scale=*/2.0, {}, e);
  }
  ASSERT_EQ(e.histogram.size(), static_cast<std::size_t>(J * (E::kHistogramBins + 1)));
  // Joint 0 at input size: 0, 2, 4, 6, 20 -> median 4 (mean would be 6.4); within a bin.
  EXPECT_NEAR(tr::heatmap_peak_median_px(e, 0), 4.0, E::kHistogramBinPx);
  EXPECT_NEAR(tr::heatmap_peak_median_px(e, 1), 0.0, E::kHistogramBinPx);
  // All ten: five zeros, 0, 2, 4, 6, 20 -> the lower median is 0.
  EXPECT_NEAR(tr::heatmap_peak_median_px(e, -1), 0.0, E::kHistogramBinPx);
  // Past the end: with input_scale 100 every nonzero error of joint 0 overflows.
  tr::HeatmapPeakErrors far;
  for (int d : {1, 2, 3}) {
    heat.zero_();
    heat[0][20][10 + d] = 1.0f;
    tr::add_heatmap_peak_errors(heat, at::tensor({10.0f, 5.0f}).view({1, J}),
                                at::tensor({20.0f, 5.0f}).view({1, J}), 12, 1.0, 1.0,
                                /*input_scale=*/100.0, {}, far);
  }
  EXPECT_EQ(far.histogram[E::kHistogramBins], 3);  // joint 0's overflow bin
  EXPECT_EQ(tr::heatmap_peak_median_px(far, 0), E::kHistogramMaxPx);
}

// The trainer's Panoptic-15 mirror pairs every l_ joint of transport's skeleton with its r_
// joint and leaves the others alone. Catches the table drifting from the skeleton the stream
// publishes, an off-by-one or a pair mixed up (right-side peaks would count as swapped).
TEST(Criterion, Panoptic15JointMirror) {
  const auto m = tr::joint_mirror(15);
  ASSERT_EQ(m.size(), 15u);
  const auto names = mvpd::transport::panoptic15_skeleton("rig").joint_names;
  ASSERT_EQ(names.size(), m.size());
  for (std::size_t j = 0; j < names.size(); ++j) {
    SCOPED_TRACE(names[j]);
    const auto& n = names[j];
    if (n.rfind("l_", 0) != 0 && n.rfind("r_", 0) != 0) {
      EXPECT_EQ(m[j], -1);
      continue;
    }
    ASSERT_GE(m[j], 0);
    const std::string want = (n[0] == 'l' ? "r_" : "l_") + n.substr(2);
    EXPECT_EQ(names[static_cast<std::size_t>(m[j])], want);
  }
  EXPECT_TRUE(tr::joint_mirror(14).empty());  // no table for a format it does not know
}

// Catches a projection that ignores R, T, the principal point or the +1e-5 guard's place.
TEST(Criterion, ProjectPose) {
  inf::ViewCamera cam;
  cam.R = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  cam.T = {0, 0, -1000};
  cam.fx = 500;
  cam.fy = 400;
  cam.cx = 320;
  cam.cy = 240;
  auto px = tr::project_pose(at::tensor({100.0f, -50.0f, 1000.0f}).view({1, 3}), cam);
  // x_cam = (100, -50, 2000): (320 + 500 * 0.05, 240 - 400 * 0.025).
  EXPECT_NEAR(px[0][0].item<double>(), 345.0, 1e-3);
  EXPECT_NEAR(px[0][1].item<double>(), 230.0, 1e-3);
}

// The whole criterion on a hand-made two-layer output: a perfect final layer has zero pose
// losses; the first layer, 40 mm off in x on every joint, has L1 = 40 / 3 per coordinate mean.
// Catches wrong per-layer matching, normalisation by num_samples or the loss weights.
TEST(Criterion, SetCriterionHandValues) {
  auto model = space_config();
  model.num_instance = 2;
  model.num_keypoints = 2;
  const int64_t N = 2, J = 2;
  auto gt_mm = at::tensor({100.0f, 200.0f, 900.0f, 150.0f, 250.0f, 1300.0f}).view({1, J, 3});
  auto gt_norm = tr::mm_to_norm(gt_mm, model);
  auto far = at::full({1, J, 3}, 0.9f);
  inf::NetworkOutput out;
  auto shifted = gt_norm.clone();
  shifted.select(2, 0).add_(40.0 / 8000.0);
  // Layer 0: query 1 is the person (shifted), layer 1: query 0 is the person (exact).
  out.poses.push_back(at::cat({far, shifted}, 0).view({1, N * J, 3}));
  out.poses.push_back(at::cat({gt_norm, far}, 0).view({1, N * J, 3}));
  out.logits.push_back(at::tensor({0.0f, -4.0f, 0.0f, 2.0f}).view({1, N, 2}));
  out.logits.push_back(at::tensor({0.0f, 2.0f, 0.0f, -4.0f}).view({1, N, 2}));
  tr::Target target;
  target.joints_mm = gt_mm;
  target.vis = at::ones({1, J});
  tr::LossConfig cfg;
  cfg.use_perprojection = false;
  const auto losses = tr::compute_losses(out, target, {}, model, cfg);
  ASSERT_EQ(losses.layers.size(), 2u);
  EXPECT_NEAR(losses.layers[0].perjoint.item<double>(), 40.0 / 3.0, 2e-3);
  EXPECT_NEAR(losses.layers[1].perjoint.item<double>(), 0.0, 2e-3);
  // Focal loss of each layer: query matched has target (0, 1), the other (0, 0); * N / 1.
  auto focal = [](double x, double t) {
    const double p = 1 / (1 + std::exp(-x));
    const double ce = -(t * std::log(p) + (1 - t) * std::log(1 - p));
    const double pt = p * t + (1 - p) * (1 - t);
    return (0.25 * t + 0.75 * (1 - t)) * ce * (1 - pt) * (1 - pt);
  };
  const double ce = (focal(0, 0) + focal(-4, 0) + focal(0, 0) + focal(2, 1)) / 2 * 2;
  EXPECT_NEAR(losses.layers[0].ce.item<double>(), ce, 1e-5);
  EXPECT_NEAR(losses.layers[1].ce.item<double>(), ce, 1e-5);
  EXPECT_NEAR(losses.total.item<double>(), 2 * (2 * ce) + 5 * (40.0 / 3.0), 1e-2);
  // Without aux_loss only the final layer counts.
  cfg.aux_loss = false;
  EXPECT_NEAR(tr::compute_losses(out, target, {}, model, cfg).total.item<double>(), 2 * ce, 1e-4);
}

namespace {

// A camera at `eye` looking at `target` (z up), 640x480, f = 500 px, with `k1` radial distortion.
inf::ViewInput look_at(std::array<double, 3> eye, std::array<double, 3> target, double k1) {
  auto sub = [](auto a, auto b) {
    return std::array<double, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  };
  auto norm = [](std::array<double, 3> a) {
    const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    return std::array<double, 3>{a[0] / n, a[1] / n, a[2] / n};
  };
  auto cross = [](auto a, auto b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                 a[0] * b[1] - a[1] * b[0]};
  };
  const auto z = norm(sub(target, eye));
  const auto x = norm(cross(z, std::array<double, 3>{0, 0, 1}));
  const auto y = cross(z, x);
  inf::ViewInput v;
  v.camera.R = {x, y, z};
  v.camera.T = eye;
  v.camera.fx = v.camera.fy = 500;
  v.camera.cx = 320;
  v.camera.cy = 240;
  v.camera.k = {k1, 0, 0};
  v.camera.width = 640;
  v.camera.height = 480;
  v.affine = inf::official_affine(640, 480, 256, 192);
  return v;
}

}  // namespace

// Catches a triangulation that does not invert the projection (rotation, affine, distortion or
// heatmap scale wrong): Gaussians at the exact projections of three joints in four views, one
// of them distorted, triangulate to within the quarter-pixel rounding (1 heatmap pixel is 10
// raw pixels, ~80 mm at 4 m); and one view's peak moved 6 heatmap pixels away pulls the
// all-views point far off while the consensus drops that view.
TEST(Criterion, TriangulatedPeakErrors) {
  std::vector<inf::ViewInput> views{
      look_at({4000, 0, 1500}, {0, 0, 1000}, 0.0), look_at({0, 4000, 1500}, {0, 0, 1000}, -0.1),
      look_at({-4000, 0, 1500}, {0, 0, 1000}, 0.0), look_at({0, -4000, 1500}, {0, 0, 1000}, 0.0)};
  const auto gt =
      at::tensor({0.0, 0.0, 1000.0, 300.0, -200.0, 1500.0, -250.0, 150.0, 300.0}, at::kDouble)
          .view({1, 3, 3});
  const int64_t J = 3, h = 48, w = 64;
  const double input_per_heat = 4.0;
  std::vector<at::Tensor> heat, xs, ys;
  for (const auto& v : views) {
    auto uv = tr::project_pose(gt.view({J, 3}), v.camera);  // raw pixels
    const auto& a = v.affine;
    auto u = uv.select(1, 0), q = uv.select(1, 1);
    auto hx = ((a[0] * u + a[1] * q + a[2]) / input_per_heat).to(at::kFloat).view({1, J});
    auto hy = ((a[3] * u + a[4] * q + a[5]) / input_per_heat).to(at::kFloat).view({1, J});
    auto gx = at::arange(w, at::kFloat).view({1, 1, w}),
         gy = at::arange(h, at::kFloat).view({1, h, 1});
    heat.push_back(
        at::exp(-((gx - hx.view({J, 1, 1})).pow(2) + (gy - hy.view({J, 1, 1})).pow(2)) / 8.0));
    xs.push_back(hx);
    ys.push_back(hy);
  }
  tr::TriangulatedPeakErrors exact;
  tr::add_triangulated_peak_errors(heat, xs, ys, views, input_per_heat, gt, 8, 4.0, exact);
  ASSERT_EQ(exact.all_views.count, (std::vector<std::int64_t>{1, 1, 1}));
  for (int j = 0; j < J; ++j) {
    EXPECT_LT(exact.all_views.error_sum[j], 25.0) << j;
    EXPECT_EQ(exact.consensus.views[j], 4) << j;  // every view agrees
  }
  EXPECT_LT(tr::triangulated_median_mm(exact.all_views, -1), 25.0);

  // View 0's joint 0 peak moved 6 heatmap pixels to the right.
  auto moved = heat;
  const double px = xs[0][0][0].item<double>(), py = ys[0][0][0].item<double>();
  auto gx = at::arange(w, at::kFloat).view({1, w}), gy = at::arange(h, at::kFloat).view({h, 1});
  moved[0] = heat[0].clone();
  moved[0][0] = at::exp(-((gx - (px + 6)).pow(2) + (gy - py).pow(2)) / 8.0);
  tr::TriangulatedPeakErrors off;
  tr::add_triangulated_peak_errors(moved, xs, ys, views, input_per_heat, gt, 8, 4.0, off);
  EXPECT_GT(off.all_views.error_sum[0], 100.0);
  EXPECT_LT(off.consensus.error_sum[0], 25.0);
  EXPECT_EQ(off.consensus.views[0], 3);
}
