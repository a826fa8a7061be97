// Each function names the official code it follows; shapes are batch 1.
#include "mvpd/training/criterion.hpp"

#include <ATen/ATen.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "mvpd/base/assignment.hpp"
#include "mvpd/base/panoptic15.hpp"
#include "mvpd/inference/peak_triangulation.hpp"

namespace mvpd::training {
namespace {

at::Tensor space_tensor(const std::array<double, 3>& v, const at::TensorOptions& opts) {
  return at::tensor(std::vector<float>{static_cast<float>(v[0]), static_cast<float>(v[1]),
                                       static_cast<float>(v[2])},
                    opts.dtype(at::kFloat));
}

template <typename T>
void size_to(std::vector<T>& v, std::size_t n) {
  if (v.size() != n) v.assign(n, T{});
}

}  // namespace

void add_heatmap_peak_errors(const at::Tensor& heat, const at::Tensor& x, const at::Tensor& y,
                             int search, double hit_radius, double scale, double input_scale,
                             const std::vector<int>& mirror, HeatmapPeakErrors& into) {
  using E = HeatmapPeakErrors;
  const int64_t J = heat.size(0), h = heat.size(1), w = heat.size(2);
  const auto nj = static_cast<std::size_t>(J);
  // Each field separately: a state saved before the newer ones existed has the older ones sized.
  size_to(into.error_sum, nj);
  size_to(into.count, nj);
  size_to(into.hits, nj);
  size_to(into.swapped, nj);
  size_to(into.same_side_error_sum, nj);
  size_to(into.swapped_error_sum, nj);
  size_to(into.histogram, nj * (E::kHistogramBins + 1));
  const bool has_mirror = static_cast<int64_t>(mirror.size()) == J;
  const auto map = heat.detach().to(at::kCPU, at::kFloat).contiguous();
  const auto xs = x.to(at::kFloat).contiguous(), ys = y.to(at::kFloat).contiguous();
  const float* m = map.data_ptr<float>();
  const auto px = xs.accessor<float, 2>(), py = ys.accessor<float, 2>();
  const auto inside = [&](double gx, double gy) {
    return gx >= 0 && gx <= w - 1 && gy >= 0 && gy <= h - 1;  // also false for NaN
  };
  for (int64_t g = 0; g < xs.size(0); ++g) {
    for (int64_t j = 0; j < J; ++j) {
      const double gx = px[g][j], gy = py[g][j];
      if (!inside(gx, gy)) continue;
      const auto [bx, by] = inference::window_peak(m + j * h * w, static_cast<int>(h),
                                                   static_cast<int>(w), gx, gy, search);
      const double d = std::hypot(bx - gx, by - gy);
      into.error_sum[j] += d * scale;
      ++into.count[j];
      if (d <= hit_radius) ++into.hits[j];
      bool swapped = false;
      if (has_mirror) {
        const int k = mirror[j];
        if (k >= 0 && k < J && k != j) {
          const double mx = px[g][k], my = py[g][k];
          swapped = inside(mx, my) && std::hypot(bx - mx, by - my) < d;
        }
      }
      const double d_input = d * input_scale;
      if (swapped) {
        ++into.swapped[j];
        into.swapped_error_sum[j] += d_input;
      } else {
        into.same_side_error_sum[j] += d_input;
      }
      const auto bin = static_cast<std::size_t>(
          std::min<double>(E::kHistogramBins, std::floor(d_input / E::kHistogramBinPx)));
      ++into.histogram[static_cast<std::size_t>(j) * (E::kHistogramBins + 1) + bin];
    }
  }
}

namespace {

void add_error(TriangulatedPeakErrors::Sums& sums, std::size_t j, double err, int views) {
  using E = TriangulatedPeakErrors;
  sums.error_sum[j] += err;
  ++sums.count[j];
  sums.views[j] += views;
  const auto bin = static_cast<std::size_t>(
      std::min<double>(E::kHistogramBins, std::floor(err / E::kHistogramBinMm)));
  ++sums.histogram[j * (E::kHistogramBins + 1) + bin];
}

void size_sums(TriangulatedPeakErrors::Sums& sums, std::size_t nj) {
  size_to(sums.error_sum, nj);
  size_to(sums.count, nj);
  size_to(sums.views, nj);
  size_to(sums.histogram, nj * (TriangulatedPeakErrors::kHistogramBins + 1));
}

}  // namespace

void add_triangulated_peak_errors(const std::vector<at::Tensor>& heat,
                                  const std::vector<at::Tensor>& x,
                                  const std::vector<at::Tensor>& y,
                                  const std::vector<inference::ViewInput>& views,
                                  double input_per_heat, const at::Tensor& gt_mm, int search,
                                  double inlier_heat_px, TriangulatedPeakErrors& into) {
  const std::size_t V = heat.size();
  if (V < 2 || V > 16 || x.size() != V || y.size() != V || views.size() != V) return;
  const int64_t J = heat[0].size(0), h = heat[0].size(1), w = heat[0].size(2);
  size_sums(into.all_views, static_cast<std::size_t>(J));
  size_sums(into.consensus, static_cast<std::size_t>(J));
  std::vector<at::Tensor> maps, xs, ys;
  for (std::size_t v = 0; v < V; ++v) {
    maps.push_back(heat[v].detach().to(at::kCPU, at::kFloat).contiguous());
    xs.push_back(x[v].to(at::kFloat).contiguous());
    ys.push_back(y[v].to(at::kFloat).contiguous());
  }
  const auto gt = gt_mm.to(at::kCPU, at::kDouble).contiguous();
  const auto g3 = gt.accessor<double, 3>();
  const double heat_per_input = 1.0 / input_per_heat;
  std::vector<inference::PeakRay> rays;
  for (int64_t g = 0; g < gt.size(0); ++g) {
    for (int64_t j = 0; j < J; ++j) {
      rays.clear();
      for (std::size_t v = 0; v < V; ++v) {
        const double gx = xs[v].accessor<float, 2>()[g][j], gy = ys[v].accessor<float, 2>()[g][j];
        if (!(gx >= 0 && gx <= w - 1 && gy >= 0 && gy <= h - 1)) continue;
        const float* map = maps[v].data_ptr<float>() + j * h * w;
        const auto peak = inference::refined_window_peak(map, static_cast<int>(h),
                                                         static_cast<int>(w), gx, gy, search);
        inference::PeakRay r;
        if (inference::peak_ray(peak, v, views[v], input_per_heat, r)) rays.push_back(r);
      }
      if (rays.size() < 2) continue;
      const auto error_to_gt = [&](const std::array<double, 3>& X) {
        return std::sqrt((X[0] - g3[g][j][0]) * (X[0] - g3[g][j][0]) +
                         (X[1] - g3[g][j][1]) * (X[1] - g3[g][j][1]) +
                         (X[2] - g3[g][j][2]) * (X[2] - g3[g][j][2]));
      };
      std::array<double, 3> X;
      if (!inference::rays_point(rays, (1u << rays.size()) - 1, views, X)) continue;
      const auto nj = static_cast<std::size_t>(j);
      add_error(into.all_views, nj, error_to_gt(X), static_cast<int>(rays.size()));
      inference::RayConsensus c;
      if (inference::consensus_point(rays, views, heat_per_input, inlier_heat_px, c))
        add_error(into.consensus, nj, error_to_gt(c.point), __builtin_popcount(c.mask));
    }
  }
}

double triangulated_median_mm(const TriangulatedPeakErrors::Sums& errors, int joint) {
  using E = TriangulatedPeakErrors;
  constexpr std::size_t kRow = E::kHistogramBins + 1;
  const std::size_t joints = errors.histogram.size() / kRow;
  std::int64_t n = 0;
  std::vector<std::int64_t> bins(kRow, 0);
  for (std::size_t j = 0; j < joints; ++j) {
    if (joint >= 0 && j != static_cast<std::size_t>(joint)) continue;
    for (std::size_t b = 0; b < kRow; ++b) {
      bins[b] += errors.histogram[j * kRow + b];
      n += errors.histogram[j * kRow + b];
    }
  }
  if (n == 0) return 0.0;
  const std::int64_t rank = (n - 1) / 2;
  std::int64_t seen = 0;
  for (std::size_t b = 0; b < static_cast<std::size_t>(E::kHistogramBins); ++b) {
    seen += bins[b];
    if (seen > rank) return (static_cast<double>(b) + 0.5) * E::kHistogramBinMm;
  }
  return E::kHistogramBins * E::kHistogramBinMm;
}

double heatmap_peak_median_px(const HeatmapPeakErrors& errors, int joint) {
  using E = HeatmapPeakErrors;
  constexpr std::size_t kRow = E::kHistogramBins + 1;
  const std::size_t joints = errors.histogram.size() / kRow;
  std::vector<std::int64_t> bins(kRow, 0);
  for (std::size_t j = 0; j < joints; ++j) {
    if (joint >= 0 && j != static_cast<std::size_t>(joint)) continue;
    for (std::size_t b = 0; b < kRow; ++b) bins[b] += errors.histogram[j * kRow + b];
  }
  std::int64_t n = 0;
  for (auto c : bins) n += c;
  if (n == 0) return 0.0;
  const std::int64_t rank = (n - 1) / 2;  // the lower median, 0-based
  std::int64_t seen = 0;
  for (std::size_t b = 0; b < E::kHistogramBins; ++b) {
    seen += bins[b];
    if (seen > rank) return (static_cast<double>(b) + 0.5) * E::kHistogramBinPx;
  }
  return E::kHistogramMaxPx;
}

std::vector<int> joint_mirror(int num_joints) {
  if (num_joints != static_cast<int>(kPanoptic15Joints)) return {};
  return {kPanoptic15Mirror.begin(), kPanoptic15Mirror.end()};
}

at::Tensor norm_to_mm(const at::Tensor& normalized, const inference::ModelConfig& model) {
  auto size = space_tensor(model.space_size, normalized.options());
  auto center = space_tensor(model.space_center, normalized.options());
  return normalized * size + center - size / 2.0;
}

at::Tensor mm_to_norm(const at::Tensor& mm, const inference::ModelConfig& model) {
  auto size = space_tensor(model.space_size, mm.options());
  auto center = space_tensor(model.space_center, mm.options());
  return (mm - center + size / 2.0) / size;
}

at::Tensor sigmoid_focal_loss(const at::Tensor& logits, const at::Tensor& targets,
                              double num_samples, double alpha, double gamma) {
  auto prob = logits.sigmoid();
  auto ce = at::binary_cross_entropy_with_logits(logits, targets, {}, {}, at::Reduction::None);
  auto p_t = prob * targets + (1 - prob) * (1 - targets);
  auto loss = ce * at::pow(1 - p_t, gamma);
  if (alpha >= 0) loss = (alpha * targets + (1 - alpha) * (1 - targets)) * loss;
  return loss.mean(1).sum() / num_samples;
}

at::Tensor matching_cost(const at::Tensor& logits, const at::Tensor& poses_norm,
                         const at::Tensor& gt_mm, const inference::ModelConfig& model,
                         const LossConfig& config) {
  at::NoGradGuard no_grad;
  const int64_t N = poses_norm.size(0), G = gt_mm.size(0);
  auto prob = logits.detach().sigmoid().select(1, 1);  // class 1 = person
  const double a = config.focal_alpha, g = config.focal_gamma;
  auto neg = (1 - a) * at::pow(prob, g) * (-(1 - prob + 1e-8).log());
  auto pos = a * at::pow(1 - prob, g) * (-(prob + 1e-8).log());
  auto cost_class = (pos - neg).unsqueeze(1).expand({N, G});
  at::Tensor out_pose = poses_norm.detach(), tgt_pose = gt_mm;
  if (config.abs_match) {
    out_pose = norm_to_mm(out_pose, model);
  } else {
    tgt_pose = mm_to_norm(tgt_pose, model);
  }
  auto cost_pose = at::cdist(out_pose.reshape({N, -1}), tgt_pose.reshape({G, -1}), 1);
  if (config.abs_match) cost_pose = 0.01 * cost_pose;
  return config.cost_pose * cost_pose + config.cost_class * cost_class;
}

std::vector<std::pair<int64_t, int64_t>> match(const at::Tensor& logits,
                                               const at::Tensor& poses_norm,
                                               const at::Tensor& gt_mm,
                                               const inference::ModelConfig& model,
                                               const LossConfig& config) {
  std::vector<std::pair<int64_t, int64_t>> out;
  if (gt_mm.size(0) == 0) return out;
  auto c = matching_cost(logits, poses_norm, gt_mm, model, config)
               .to(at::kCPU, at::kDouble)
               .contiguous();
  const int rows = static_cast<int>(c.size(0)), cols = static_cast<int>(c.size(1));
  std::vector<double> cost(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  for (auto [r, k] : linear_sum_assignment(cost, rows, cols)) out.emplace_back(r, k);
  return out;
}

// project_point_radial: x_cam = R (X - T); y = x_cam[:2] / (x_cam[2] + 1e-5); radial (k1 r2 + k2 r4
// + k3 r6) and tangential (p1, p2) distortion; pixels = f * y + c.
at::Tensor project_pose(const at::Tensor& points_mm, const inference::ViewCamera& cam) {
  auto opts = points_mm.options();
  std::vector<float> Rv;
  for (const auto& row : cam.R)
    for (double x : row) Rv.push_back(static_cast<float>(x));
  auto R = at::tensor(Rv, opts).view({3, 3});
  auto T = at::tensor(std::vector<float>{static_cast<float>(cam.T[0]), static_cast<float>(cam.T[1]),
                                         static_cast<float>(cam.T[2])},
                      opts);
  auto shape = points_mm.sizes().vec();
  auto x = points_mm.reshape({-1, 3});
  auto xcam = at::matmul(x - T, R.t());  // [n, 3]
  auto y = xcam.slice(1, 0, 2) / (xcam.slice(1, 2, 3) + 1e-5);
  auto r2 = (y * y).sum(1, true);
  auto radial = 1 + cam.k[0] * r2 + cam.k[1] * r2 * r2 + cam.k[2] * r2 * r2 * r2;
  auto y0 = y.slice(1, 0, 1), y1 = y.slice(1, 1, 2);
  auto tan = cam.p[0] * y1 + cam.p[1] * y0;
  auto corr = radial + 2 * tan;
  auto yd = y * corr + at::cat({cam.p[1] * r2, cam.p[0] * r2}, 1);
  auto f =
      at::tensor(std::vector<float>{static_cast<float>(cam.fx), static_cast<float>(cam.fy)}, opts);
  auto c =
      at::tensor(std::vector<float>{static_cast<float>(cam.cx), static_cast<float>(cam.cy)}, opts);
  auto px = yd * f + c;
  shape.back() = 2;
  return px.reshape(shape);
}

Losses compute_losses(const inference::NetworkOutput& out, const Target& target,
                      const std::vector<inference::ViewInput>& views,
                      const inference::ModelConfig& model, const LossConfig& config) {
  const int64_t N = model.num_instance, J = model.output_joints();
  const int64_t G = target.joints_mm.size(0);
  const int64_t V = static_cast<int64_t>(views.size());
  const auto opts = out.logits.back().options();
  // Official: num_samples = clamp(sum num_person / world_size, min=1).
  const double num_samples = std::max<double>(1.0, static_cast<double>(G));
  auto gt_mm = target.joints_mm.to(opts.device(), at::kFloat);
  auto vis3d = target.vis.to(opts.device(), at::kFloat);

  // joints_vis of every view: the ground-truth joint projects into the raw image.
  std::vector<at::Tensor> gt_px, vis2d;
  if (config.use_perprojection && G > 0) {
    for (const auto& view : views) {
      auto px = project_pose(gt_mm, view.camera);  // [G, J, 2]
      auto inside = (px.select(2, 0) >= 0) & (px.select(2, 1) >= 0) &
                    (px.select(2, 0) < view.camera.width) & (px.select(2, 1) < view.camera.height);
      gt_px.push_back(px);
      vis2d.push_back(inside.to(at::kFloat) * vis3d);
    }
  }

  Losses losses;
  const int64_t L = static_cast<int64_t>(out.logits.size());
  const int64_t first = config.aux_loss ? 0 : L - 1;
  at::Tensor total = at::zeros({}, opts);
  for (int64_t l = 0; l < L; ++l) {
    LayerLosses ll;
    auto logits = out.logits[l].squeeze(0);                // [N, 2]
    auto poses = out.poses[l].squeeze(0).view({N, J, 3});  // normalised
    const auto pairs = match(logits, poses, gt_mm, model, config);

    // loss_labels: one-hot of class 1 for matched predictions, all-zero rows otherwise.
    auto onehot = at::zeros({N, 2}, opts);
    std::vector<int64_t> src, tgt;
    for (auto [s, t] : pairs) {
      src.push_back(s);
      tgt.push_back(t);
    }
    auto src_idx = at::tensor(src, at::TensorOptions().dtype(at::kLong)).to(opts.device());
    auto tgt_idx = at::tensor(tgt, at::TensorOptions().dtype(at::kLong)).to(opts.device());
    if (!src.empty()) onehot.index_put_({src_idx, at::ones_like(src_idx)}, 1.0);
    ll.ce = sigmoid_focal_loss(logits.unsqueeze(0), onehot.unsqueeze(0), num_samples,
                               config.focal_alpha, config.focal_gamma) *
            static_cast<double>(N);

    {
      at::NoGradGuard ng;
      auto prob = logits.detach().sigmoid().select(1, 1);
      ll.cardinality_error = std::abs((prob > 0.5).sum().item<double>() - static_cast<double>(G));
      if (!src.empty()) {
        auto matched = logits.detach().index_select(0, src_idx).argmax(1);
        ll.class_error = 100.0 - 100.0 * (matched == 1).to(at::kDouble).mean().item<double>();
      }
    }

    if (src.empty()) {
      ll.perjoint = at::zeros({}, opts);
      ll.perprojection = at::zeros({}, opts);
    } else {
      // loss_poses with loss_pose_normalize False: L1 in mm, weighted by joints_3d_vis.
      auto src_mm = norm_to_mm(poses.index_select(0, src_idx), model);  // [M, J, 3]
      auto tgt_mm = gt_mm.index_select(0, tgt_idx);
      auto w3 = vis3d.index_select(0, tgt_idx).unsqueeze(-1);
      auto l1 = (src_mm * w3 - tgt_mm * w3).abs();
      ll.perjoint = (l1.sum(0) / num_samples).mean();
      if (config.use_perprojection) {
        std::vector<at::Tensor> per_view;
        for (int64_t v = 0; v < V; ++v) {
          auto pp = project_pose(src_mm, views[v].camera);
          auto gp = gt_px[v].index_select(0, tgt_idx);
          auto w2 = vis2d[v].index_select(0, tgt_idx).unsqueeze(-1);
          per_view.push_back((pp * w2 - gp * w2).abs());  // [M, J, 2]
        }
        auto all = at::cat(per_view, 0);
        auto proj = (all.sum(0) / (num_samples * static_cast<double>(V))).mean();
        // Official guard against exploding projections (points behind a camera).
        if (proj.item<double>() > 1e5) proj = proj * 0.0;
        ll.perprojection = proj;
      } else {
        ll.perprojection = at::zeros({}, opts);
      }
    }
    if (l >= first) {
      total = total + config.weight_ce * ll.ce + config.weight_perjoint * ll.perjoint;
      if (config.use_perprojection && config.weight_perprojection != 0)
        total = total + config.weight_perprojection * ll.perprojection;
    }
    losses.layers.push_back(std::move(ll));
  }
  losses.total = total;
  return losses;
}

}  // namespace mvpd::training
