// Panoptic-style metrics, computed as Panoptic.evaluate of the official MvP/VoxelPose code does:
// AP at several distance thresholds, recall at those thresholds, MPJPE of the matched persons and
// Recall@500 mm. docs/evaluation.md states each rule with a worked example.
//
// Pure functions of their inputs; any thread; no I/O. Errors (no ground truth at all, joint
// counts that disagree) come back as mvpd::Error with the frame and row named.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/evaluation/frames.hpp"

namespace mvpd::evaluation {

struct PanopticOptions {
  // np.arange(25, 155, 25) in the official code.
  std::vector<double> thresholds_mm{25, 50, 75, 100, 125, 150};
  double mpjpe_threshold_mm = 500.0;   // _eval_list_to_mpjpe(threshold=500)
  double recall_threshold_mm = 500.0;  // _eval_list_to_recall(threshold=500)
};

// One kept prediction, matched to its nearest ground-truth person of the same frame.
struct EvalEntry {
  double mpjpe_mm = 0.0;  // mean distance over that GT person's visible joints
  double score = 0.0;
  std::int64_t gt_id = 0;  // global GT index (GT persons of all earlier frames + index in frame)
  std::size_t frame_index = 0;  // position in the frame list
  std::size_t row = 0;          // position of the row in the frame's pred list
};

struct ThresholdResult {
  double threshold_mm = 0.0;
  double ap = 0.0;
  double recall = 0.0;  // #TP / (total_gt + 1e-5), the value the official code returns
  std::size_t true_positives = 0;
  std::size_t false_positives = 0;
};

struct PanopticMetrics {
  std::vector<ThresholdResult> thresholds;
  double mpjpe_mm = 0.0;  // +inf when no prediction matched within mpjpe_threshold_mm
  std::size_t mpjpe_matched = 0;
  double recall_500mm = 0.0;  // (unique GT ids within recall_threshold_mm) / total_gt
  double recall_threshold_mm = 500.0;
  std::size_t total_gt = 0;
  std::size_t frames = 0;
  std::size_t frames_without_gt = 0;      // skipped entirely, as the official code does
  std::size_t kept_rows = 0;              // rows with valid >= 0 in frames that have GT
  std::size_t dropped_rows = 0;           // rows with valid < 0 in frames that have GT
  std::vector<EvalEntry> entries;         // the official eval_list, in insertion order
  std::vector<std::size_t> sorted_order;  // indices into entries after the stable score sort
};

// The distance every Panoptic-style rule (and the tracking metrics) uses: the mean over the joints
// visible in `gt` of ||pred_j - gt_j||, summed as numpy does. NaN when no joint is visible.
// `scratch` is reused storage (any contents). The joint counts must agree (not checked).
double mean_visible_distance(const PredRow& pose, const GtPerson& gt, std::vector<double>& scratch);

// Builds the official eval_list: one entry per kept row of every frame that has GT; each entry
// holds the row's distance to, and the global id of, its nearest GT person (first on ties; a GT
// person without visible joints has distance NaN, and a NaN wins argmin as in numpy).
// Sets *total_gt to the number of GT persons. Fails when joint counts disagree.
Result<std::vector<EvalEntry>> build_eval_list(const std::vector<Frame>& frames,
                                               std::size_t* total_gt);

// Python's list.sort(key=score, reverse=True): descending score, ties keep insertion order.
std::vector<std::size_t> sort_by_score(const std::vector<EvalEntry>& entries);

// _eval_list_to_ap at one threshold, walking entries in `order`.
ThresholdResult average_precision(const std::vector<EvalEntry>& entries,
                                  const std::vector<std::size_t>& order, std::size_t total_gt,
                                  double threshold_mm);

// _eval_list_to_mpjpe: mean distance of the one-to-one matches within threshold_mm (+inf if
// none); *matched (optional) receives their count.
double matched_mpjpe(const std::vector<EvalEntry>& entries, const std::vector<std::size_t>& order,
                     double threshold_mm, std::size_t* matched = nullptr);

// _eval_list_to_recall: GT persons that have any entry within threshold_mm, over total_gt.
double recall_at(const std::vector<EvalEntry>& entries, std::size_t total_gt, double threshold_mm);

// Everything above. Fails when there is no GT person at all (the official code divides by zero)
// or the joint counts disagree.
Result<PanopticMetrics> evaluate_panoptic(const std::vector<Frame>& frames,
                                          const PanopticOptions& options = {});

}  // namespace mvpd::evaluation
