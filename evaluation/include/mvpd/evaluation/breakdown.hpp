// Where the error of the matched poses comes from: how far each skeleton's centre is off, how far
// its shape is off once centred, the mean signed offset per axis, the error per joint, the widths
// across the body (shoulders, hips, wrist to wrist, ...) against the truth, and how many kept rows
// each ground-truth person gets (duplicates). Not a metric of the MvP paper: it explains one.
//
// The matches are the ones the Panoptic MPJPE uses (each GT person's first entry, in score order,
// within the MPJPE threshold), so the breakdown describes the same poses that MPJPE averages.
//
// Pure functions of their inputs; any thread; no I/O.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/evaluation/frames.hpp"
#include "mvpd/evaluation/panoptic.hpp"

namespace mvpd::evaluation {

// One distance across the body (a left joint to its right partner) over the matched persons in
// whose ground truth both joints are visible.
struct WidthResult {
  std::string name;       // "shoulders", "elbows", "wrists", "hips", "knees", "ankles"
  double pred_mm = 0.0;   // mean predicted width
  double gt_mm = 0.0;     // mean true width of the same persons
  double ratio = 0.0;     // pred_mm / gt_mm (1 = right on average; below 1 = shrunk)
  std::size_t count = 0;  // persons it is averaged over
};

struct PoseBreakdown {
  std::size_t matched = 0;     // persons described (the MPJPE's matches)
  std::size_t gt_persons = 0;  // GT persons in frames that have any
  std::size_t kept_rows = 0;   // kept rows in those frames
  // kept_rows / gt_persons: 1 when every person is reported once and nothing else is kept.
  double rows_per_gt_person = 0.0;
  // Mean over matches of || mean of the predicted joints - mean of the true joints || (the joints
  // visible in the GT); NaN when nothing matched.
  double centre_error_mm = 0.0;
  // Mean over matches of the MPJPE after each pose's own centre is subtracted: the shape error.
  double centred_mpjpe_mm = 0.0;
  // Mean signed predicted - true coordinate per axis over every matched visible joint.
  Point3 mean_offset_mm{0.0, 0.0, 0.0};
  std::vector<double> per_joint_mm;  // mean error of joint j over the matches seeing it
  std::vector<std::size_t> per_joint_count;
  // Only for the 15 Panoptic joints (base/panoptic15.hpp: the order of the authors' Panoptic data
  // and of mvpd's synthetic source), left to right in that order.
  std::vector<WidthResult> widths;
};

// The breakdown of `metrics` (evaluate_panoptic of the same frames and options). Fails when the
// metrics do not belong to these frames (an entry naming a frame, row or GT person they lack).
Result<PoseBreakdown> pose_breakdown(const std::vector<Frame>& frames,
                                     const PanopticMetrics& metrics, double mpjpe_threshold_mm);

}  // namespace mvpd::evaluation
