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
// A peak is "swapped" when it lies nearer the same person's mirror joint (left for right) than
// the joint itself: on a left/right symmetric person a heatmap can only split its mass between
// the two sides, and this says how often the peak took the wrong one.
struct HeatmapPeakErrors {
  // Histogram of the errors at the model's input size, per joint, for medians in bounded memory:
  // kHistogramBins bins of kHistogramBinPx, then one overflow bin (errors >= kHistogramMaxPx).
  static constexpr double kHistogramBinPx = 0.25;
  static constexpr int kHistogramBins = 256;
  static constexpr double kHistogramMaxPx = kHistogramBinPx * kHistogramBins;  // 64 px

  std::vector<double> error_sum;      // [J] distance peak - ground truth, heatmap pixels x scale
  std::vector<std::int64_t> count;    // [J] ground-truth joints inside the map
  std::vector<std::int64_t> hits;     // [J] of those, peaks within hit_radius
  std::vector<std::int64_t> swapped;  // [J] of those, peaks nearer the mirror joint
  std::vector<double> same_side_error_sum;  // [J] input pixels, peaks not swapped
  std::vector<double> swapped_error_sum;    // [J] input pixels, swapped peaks (to the joint)
  std::vector<std::int64_t> histogram;      // [J * (kHistogramBins + 1)] input pixels
};

// heat [J, h, w]; x, y [G, J] (float32, CPU) the exact joint positions in heatmap pixels. For
// every ground-truth joint inside the map, the peak of its joint's heatmap within `search`
// heatmap pixels (a square window around the rounded position: another person's same joint
// farther away is not taken, a left/right confusion within it is). `hit_radius` is in heatmap
// pixels; distances are added multiplied by `scale` (e.g. raw-image pixels per heatmap pixel)
// into error_sum, and by `input_scale` (the model's input pixels per heatmap pixel) into the
// same-side / swapped sums and the histogram. `mirror` [J]: each joint's left/right counterpart,
// -1 for none (a joint whose mirror is outside the map or absent is never swapped); empty: no
// joint has one. Adds to `into`, resizing each of its vectors to its size for J on first use (a
// run saved before a field existed resumes with it at zero). Errors: none (a `mirror` of the
// wrong size or with entries out of range counts as no mirror).
void add_heatmap_peak_errors(const at::Tensor& heat, const at::Tensor& x, const at::Tensor& y,
                             int search, double hit_radius, double scale, double input_scale,
                             const std::vector<int>& mirror, HeatmapPeakErrors& into);

// The joints triangulated from the heatmap peaks of every view: what a classical 2-D-then-3-D
// pipeline would make of the same heatmaps, so that the decoder's error can be set against what
// its features hold. For every ground-truth joint inside the map of at least two views, in each
// such view the peak of its heatmap within `search` heatmap pixels of its projection (moved a
// quarter pixel towards the higher neighbour on each axis, as SimpleBaselines' get_final_preds
// does), taken back to raw-image pixels and undistorted; then the linear least-squares point of
// those rays (DLT) from all of them, and from the consensus, as RANSAC over view pairs: the
// point of a pair, the views that reproject within `inlier_heat_px` of their peaks, the pair
// with the most such views, then the point of those (a peak on an occluded or mirrored joint
// pulls a plain least-squares point far off). Errors are to the ground-truth joint, in mm.
struct TriangulatedPeakErrors {
  static constexpr double kHistogramBinMm = 2.0;
  static constexpr int kHistogramBins = 500;  // to 1000 mm, then one overflow bin
  struct Sums {
    std::vector<double> error_sum;        // [J] mm
    std::vector<std::int64_t> count;      // [J] joints triangulated
    std::vector<std::int64_t> views;      // [J] views used, summed (per joint: / count)
    std::vector<std::int64_t> histogram;  // [J * (kHistogramBins + 1)]
  };
  Sums all_views, consensus;
};

// heat[v] [J, h, w] of view v; x[v], y[v] [G, J] (float32, CPU) the exact joint positions in
// heatmap pixels; `input_per_heat` the model's input pixels per heatmap pixel; each view's
// camera and raw-image -> input affine; gt_mm [G, J, 3]. Adds to `into` (vectors sized for J on
// first use). At most 16 views (more: nothing is added). Errors: none (a joint whose rays are
// degenerate is skipped).
void add_triangulated_peak_errors(const std::vector<at::Tensor>& heat,
                                  const std::vector<at::Tensor>& x,
                                  const std::vector<at::Tensor>& y,
                                  const std::vector<inference::ViewInput>& views,
                                  double input_per_heat, const at::Tensor& gt_mm, int search,
                                  double inlier_heat_px, TriangulatedPeakErrors& into);

// The median of `joint` (-1: all joints) from the histogram: the centre of the bin holding the
// lower median, the histogram's end when that is the overflow bin, 0 when nothing was counted.
double triangulated_median_mm(const TriangulatedPeakErrors::Sums& errors, int joint);

// The median error at the model's input size of `joint` (-1: all joints together), from the
// histogram: the centre of the bin holding the lower median, kHistogramMaxPx when that is the
// overflow bin, 0 when nothing was counted.
double heatmap_peak_median_px(const HeatmapPeakErrors& errors, int joint);

// Each joint's left/right mirror for a pose format of `num_joints` joints, -1 for none; empty
// for a format without a known mirror. 15: Panoptic-15, the order of the MvP Panoptic models,
// capture/'s synthetic people and transport's panoptic15_skeleton (training may not depend on
// transport; a test checks the two agree): neck, nose, mid-hip unpaired, shoulders, elbows,
// wrists, hips, knees and ankles left <-> right.
std::vector<int> joint_mirror(int num_joints);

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
