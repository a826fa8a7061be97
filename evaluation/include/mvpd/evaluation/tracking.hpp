// Tracking metrics in 3D: the CLEAR MOT metrics (Bernardin & Stiefelhagen, "Evaluating Multiple
// Object Tracking Performance: The CLEAR MOT Metrics", 2008), the identity metrics IDF1/IDP/IDR
// (Ristani et al., "Performance Measures and a Data Set for Multi-Target, Multi-Camera
// Tracking", 2016) and a jitter measure (mean joint acceleration error against ground truth).
// docs/evaluation.md defines each with a worked example.
//
// A ground-truth person and a kept prediction can match iff their distance, the mean over the
// GT's visible joints of the joint distance (mean_visible_distance, as Panoptic MPJPE), is
// strictly below threshold_mm (as Recall@500 compares). Frames are taken in the order given,
// which must be temporal (strictly increasing "frame" labels).
//
// Pure functions of their inputs; any thread; no I/O; never throw. Bad input (a GT person or a
// tracked-mode prediction without an id, an id twice in one frame, frames out of order, no GT at
// all) comes back as kInvalidInput naming the place ("frames[3].pred[1]: ...").
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/evaluation/frames.hpp"

namespace mvpd::evaluation {

struct TrackingOptions {
  double threshold_mm = 500.0;  // the match distance; 0 < threshold_mm <= 1e9
  // The raw network output: predictions carry no ids, and each kept row is a fresh hypothesis in
  // every frame (no correspondence is carried over). Only the identity-free values are defined:
  // MOTP, false positives, misses, fragmentations and the jitter; MOTA, id switches and IDF1 /
  // IDP / IDR are NaN (JSON null). Lets the raw and the tracked stream be compared.
  bool untracked_predictions = false;
};

// One CLEAR MOT correspondence.
struct TrackingMatch {
  std::size_t frame_index = 0;  // position in the frame list
  std::size_t gt = 0;           // index into that frame's gt list
  std::size_t row = 0;          // index into that frame's pred list
  double distance_mm = 0.0;
  bool carried = false;    // kept from the previous frame's correspondence (step 1)
  bool id_switch = false;  // the GT's matched pred id differs from its last matched one
};

struct TrackingMetrics {
  double threshold_mm = 500.0;
  bool identities = true;  // false with untracked_predictions

  std::size_t frames = 0;
  std::size_t gt_persons = 0;    // present GT persons summed over frames (the MOTA denominator)
  std::size_t pred_persons = 0;  // kept prediction rows summed over frames
  std::size_t gt_tracks = 0;     // distinct GT ids
  std::size_t pred_tracks = 0;   // distinct prediction ids (0 with untracked_predictions)

  // CLEAR MOT.
  std::size_t matches = 0;          // correspondences over all frames (incl. those with a switch)
  std::size_t false_positives = 0;  // kept rows without a correspondence
  std::size_t misses = 0;           // present GT persons without a correspondence
  std::size_t id_switches = 0;      // mismatches
  std::size_t fragmentations = 0;   // tracked -> untracked -> tracked, per GT track
  double mota = 0.0;                // 1 - (misses + FP + IDSW) / gt_persons; NaN when untracked
  double motp_mm = 0.0;             // mean distance of the matches; NaN without a match

  // Identity metrics (one global GT-track <-> pred-track assignment maximising IDTP).
  std::size_t idtp = 0, idfp = 0, idfn = 0;
  double idf1 = 0.0;  // 2 IDTP / (2 IDTP + IDFP + IDFN); NaN when untracked
  double idp = 0.0;   // IDTP / (IDTP + IDFP); NaN when untracked or without predictions
  double idr = 0.0;   // IDTP / (IDTP + IDFN); NaN when untracked

  // Jitter, in mm per frame^2 (frame = one unit of the "frame" label): over every GT person that
  // is matched in three adjacent entries of the file whose labels are evenly spaced (gap h), the
  // mean over its joints visible in all three of |a_pred - a_gt|, a = (x[t+1] - 2 x[t] +
  // x[t-1]) / h^2, with the matched prediction of each frame (whatever its id); then the mean
  // over those triples. NaN when there is no triple.
  std::size_t jitter_triples = 0;
  double jitter_mm_per_frame2 = 0.0;
  double pred_accel_mm_per_frame2 = 0.0;  // mean |a_pred| over the same triples and joints
  double gt_accel_mm_per_frame2 = 0.0;    // mean |a_gt|, the motion the error is relative to

  std::vector<TrackingMatch> match_list;  // in frame order, then GT order
};

// Everything above. Fails (kInvalidInput) on the bad input the file comment lists, or when the
// threshold is out of range.
Result<TrackingMetrics> evaluate_tracking(const std::vector<Frame>& frames,
                                          const TrackingOptions& options = {});

}  // namespace mvpd::evaluation
