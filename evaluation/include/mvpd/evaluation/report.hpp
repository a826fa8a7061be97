// Paper-style tables and JSON documents for the metrics. Pure functions; any thread.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mvpd/evaluation/breakdown.hpp"
#include "mvpd/evaluation/frames.hpp"
#include "mvpd/evaluation/panoptic.hpp"
#include "mvpd/evaluation/pcp.hpp"
#include "mvpd/evaluation/tracking.hpp"

namespace mvpd::evaluation {

// {"metrics": {thresholds_mm, ap, recall, ap_by_threshold, recall_by_threshold, mpjpe_mm,
// recall_500mm}, "counts": {...}} with the key names of the fixtures' expected.json. An infinite
// MPJPE (nothing matched) is written as null. With include_entries, also "eval_list".
nlohmann::json to_json(const PanopticMetrics& metrics, bool include_entries = false);

// {"metrics": {actor_pcp, avg_pcp, bone_person_pcp: {group: [per actor]}, recall_500mm},
// "counts": {...}}.
nlohmann::json to_json(const PcpMetrics& metrics);

// {"format": "tracking", "metrics": {mota, motp_mm, idf1, idp, idr, id_switches, fragmentations,
// false_positives, misses, gt_tracks, pred_tracks, matches, frames, gt_persons, pred_persons,
// idtp, idfp, idfn, threshold_mm, predictions ("tracked" | "untracked"), jitter_mm_per_frame2,
// jitter_triples, pred_accel_mm_per_frame2, gt_accel_mm_per_frame2}}. Undefined values (NaN) are
// written as null.
nlohmann::json to_json(const TrackingMetrics& metrics);

// {"matched", "gt_persons", "kept_rows", "rows_per_gt_person", "centre_error_mm",
// "centred_mpjpe_mm", "mean_offset_mm": [x, y, z], "per_joint_mm": [...], "widths": [{name,
// pred_mm, gt_mm, ratio, count}]}; NaN written as null.
nlohmann::json to_json(const PoseBreakdown& breakdown);

// The layout of the MvP paper's tables: AP25..AP150, Recall@500 and MPJPE (percent, mm), then
// recall per threshold; or PCP per bone group and actor with the average.
std::string format_table(const PanopticMetrics& metrics);
std::string format_table(const PcpMetrics& metrics, Style style);
// MOTA, MOTP, IDF1, IDP, IDR and the counts on one line each, then the jitter.
std::string format_table(const TrackingMetrics& metrics);
// The breakdown under the Panoptic table: centre and shape error, offset per axis, rows per
// person, error per joint (named for 15 joints) and the widths across the body.
std::string format_table(const PoseBreakdown& breakdown);

// One line per confidence threshold T of a sweep (rows kept iff score > T).
struct PanopticSweepPoint {
  double score_threshold = 0.0;
  PanopticMetrics metrics;
};
struct PcpSweepPoint {
  double score_threshold = 0.0;
  PcpMetrics metrics;
};
std::string format_sweep(const std::vector<PanopticSweepPoint>& points);
std::string format_sweep(const std::vector<PcpSweepPoint>& points);

}  // namespace mvpd::evaluation
