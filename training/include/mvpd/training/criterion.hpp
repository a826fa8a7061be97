// The authors' SetCriterion and HungarianMatcher (lib/models/multi_view_pose_transformer.py,
// lib/models/matcher.py, lib/core/loss.py) for one sample (batch 1, as the official configs
// train): every J consecutive joint queries form a person; each decoder layer is matched to the
// ground truth on its own and gets the same losses (aux_loss).
//
// Training-internal header (includes ATen). Pure functions, thread-safe; errors are c10::Error
// exceptions, converted by the trainer at its boundary.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mvpd/inference/core/network.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::training {

// DECODER keys of the official config that shape the loss (defaults: lib/core/config.py).
struct LossConfig {
  double weight_ce = 2.0;        // DECODER.loss_weight_loss_ce
  double weight_perjoint = 5.0;  // DECODER.loss_pose_perjoint
  // The authors compute loss_pose_perprojection (DECODER.use_loss_pose_perprojection) but leave
  // it out of weight_dict, so it only reaches their total with a weight set here (mvpd option).
  double weight_perprojection = 0.0;
  bool use_perprojection = true;  // DECODER.use_loss_pose_perprojection
  bool aux_loss = true;           // DECODER.aux_loss
  bool abs_match = true;          // DECODER.match_coord: 'abs' (mm * 0.01) or 'norm'
  double cost_class = 2.0;        // HungarianMatcher(cost_class=2., cost_pose=5.)
  double cost_pose = 5.0;
  double focal_alpha = 0.25;
  double focal_gamma = 2.0;
};

// Ground truth of one sample.
struct Target {
  at::Tensor joints_mm;  // [G, J, 3] float32, world mm (G may be 0)
  at::Tensor vis;        // [G, J] float32 3-D joint weights (joints_3d_vis), 1 = visible
};

// sigmoid_focal_loss(inputs, targets, num_samples) of the authors: elementwise RetinaNet focal
// loss, .mean(1).sum() / num_samples. inputs/targets [B, N, C].
at::Tensor sigmoid_focal_loss(const at::Tensor& logits, const at::Tensor& targets,
                              double num_samples, double alpha, double gamma);

// The matcher's cost matrix [N, G] (float32, no grad): cost_class * (pos - neg focal cost of
// class 1) + cost_pose * L1 cdist of the flattened poses (mm * 0.01 when abs_match, else
// normalised coordinates). logits [N, 2], poses_norm [N, J, 3], gt_mm [G, J, 3].
at::Tensor matching_cost(const at::Tensor& logits, const at::Tensor& poses_norm,
                         const at::Tensor& gt_mm, const inference::ModelConfig& model,
                         const LossConfig& config);

// Hungarian assignment on matching_cost: (prediction, target) pairs sorted by prediction.
std::vector<std::pair<int64_t, int64_t>> match(const at::Tensor& logits,
                                               const at::Tensor& poses_norm,
                                               const at::Tensor& gt_mm,
                                               const inference::ModelConfig& model,
                                               const LossConfig& config);

// lib/utils/cameras.py project_pose: world mm [..., 3] -> raw-image pixels [..., 2].
at::Tensor project_pose(const at::Tensor& points_mm, const inference::ViewCamera& camera);

// How well a 2-D heatmap head localises the ground-truth joints of one view (the backbone
// stage's curves). Per joint type, sums over the ground-truth joints that lie inside the map.
struct HeatmapPeakErrors {
  std::vector<double> error_sum;    // [J] distance peak - ground truth, heatmap pixels x scale
  std::vector<std::int64_t> count;  // [J] ground-truth joints inside the map
  std::vector<std::int64_t> hits;   // [J] of those, peaks within hit_radius
};

// heat [J, h, w]; x, y [G, J] (float32, CPU) the exact joint positions in heatmap pixels. For
// every ground-truth joint inside the map, the peak of its joint's heatmap within `search`
// heatmap pixels (a square window around the rounded position: another person's same joint
// farther away is not taken, a left/right confusion within it is). `hit_radius` is in heatmap
// pixels; distances are added multiplied by `scale` (e.g. raw-image pixels per heatmap pixel).
// Adds to `into`, resizing it to J entries on first use.
void add_heatmap_peak_errors(const at::Tensor& heat, const at::Tensor& x, const at::Tensor& y,
                             int search, double hit_radius, double scale, HeatmapPeakErrors& into);

at::Tensor norm_to_mm(const at::Tensor& normalized, const inference::ModelConfig& model);
at::Tensor mm_to_norm(const at::Tensor& mm, const inference::ModelConfig& model);

struct LayerLosses {
  at::Tensor ce, perjoint, perprojection;  // unweighted scalars (perprojection 0 when off)
  double class_error = 0;                  // % of matched predictions not classified as person
  double cardinality_error = 0;            // |#(score > 0.5) - G|
};

struct Losses {
  at::Tensor total;                 // weighted sum over the layers used
  std::vector<LayerLosses> layers;  // per decoder layer (last = the final output)
};

// The full criterion on a network output. `views` are the model's views (for projections).
Losses compute_losses(const inference::NetworkOutput& out, const Target& target,
                      const std::vector<inference::ViewInput>& views,
                      const inference::ModelConfig& model, const LossConfig& config);

}  // namespace mvpd::training
