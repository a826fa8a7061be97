#include "mvpd/evaluation/breakdown.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <set>

#include "mvpd/base/panoptic15.hpp"

namespace mvpd::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The widths across the body: each left joint of Panoptic-15 and its mirror.
struct Pair {
  std::string name;  // "shoulders" for l_shoulder / r_shoulder
  std::size_t left, right;
};
const std::vector<Pair>& width_pairs() {
  static const std::vector<Pair> pairs = [] {
    std::vector<Pair> p;
    for (std::size_t j = 0; j < kPanoptic15Joints; ++j) {
      const std::string name = kPanoptic15JointNames[j];
      if (kPanoptic15Mirror[j] > static_cast<int>(j) && name.rfind("l_", 0) == 0)
        p.push_back({name.substr(2) + "s", j, static_cast<std::size_t>(kPanoptic15Mirror[j])});
    }
    return p;
  }();
  return pairs;
}

double distance(const Point3& a, const Point3& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

bool visible(const GtPerson& g, std::size_t j) {
  return g.visible.empty() || g.visible[j] != 0;
}

}  // namespace

Result<PoseBreakdown> pose_breakdown(const std::vector<Frame>& frames,
                                     const PanopticMetrics& metrics, double mpjpe_threshold_mm) {
  // GT persons by global id, numbered as build_eval_list numbers them.
  std::vector<const GtPerson*> by_id;
  PoseBreakdown b;
  for (const Frame& f : frames) {
    std::size_t present = 0;
    for (const GtPerson& g : f.gt) {
      if (!g.present()) continue;
      by_id.push_back(&g);
      ++present;
    }
    if (present == 0) continue;
    for (const PredRow& p : f.pred) b.kept_rows += p.kept() ? 1 : 0;
  }
  b.gt_persons = by_id.size();
  b.rows_per_gt_person =
      b.gt_persons ? static_cast<double>(b.kept_rows) / static_cast<double>(b.gt_persons) : kNaN;

  std::size_t joints = 0;
  std::vector<double> joint_sum;
  const auto& pairs = width_pairs();
  std::vector<double> pred_width(pairs.size()), gt_width(pairs.size());
  std::vector<std::size_t> width_count(pairs.size());
  double centre_sum = 0.0, centred_sum = 0.0;
  Point3 offset_sum{0.0, 0.0, 0.0};
  std::size_t offset_count = 0;
  std::set<std::int64_t> claimed;
  for (std::size_t i : metrics.sorted_order) {
    if (i >= metrics.entries.size())
      return make_error(ErrorCode::kInvalidInput, "the metrics' sorted order names entry " +
                                                      std::to_string(i) + " of " +
                                                      std::to_string(metrics.entries.size()));
    const EvalEntry& e = metrics.entries[i];
    // matched_mpjpe's rule: the first entry of each GT person in score order, within threshold.
    if (!(e.mpjpe_mm < mpjpe_threshold_mm) || claimed.count(e.gt_id)) continue;
    claimed.insert(e.gt_id);
    if (e.gt_id < 0 || static_cast<std::size_t>(e.gt_id) >= by_id.size() ||
        e.frame_index >= frames.size() || e.row >= frames[e.frame_index].pred.size())
      return make_error(ErrorCode::kInvalidInput,
                        "an evaluation entry names frame " + std::to_string(e.frame_index) +
                            ", row " + std::to_string(e.row) + " or GT person " +
                            std::to_string(e.gt_id) + ", which the frames do not have");
    const GtPerson& g = *by_id[static_cast<std::size_t>(e.gt_id)];
    const PredRow& p = frames[e.frame_index].pred[e.row];
    if (p.joints_mm.size() != g.joints_mm.size())
      return make_error(ErrorCode::kInvalidInput, "frame " + std::to_string(e.frame_index) +
                                                      ", row " + std::to_string(e.row) +
                                                      ": joint count differs from the GT's");
    if (joints == 0) {
      joints = g.joints_mm.size();
      joint_sum.assign(joints, 0.0);
      b.per_joint_count.assign(joints, 0);
    } else if (g.joints_mm.size() != joints) {
      return make_error(ErrorCode::kInvalidInput, "GT persons have different joint counts (" +
                                                      std::to_string(joints) + " and " +
                                                      std::to_string(g.joints_mm.size()) + ")");
    }
    Point3 pc{0, 0, 0}, gc{0, 0, 0};
    std::size_t n = 0;
    for (std::size_t j = 0; j < joints; ++j) {
      if (!visible(g, j)) continue;
      ++n;
      for (int k = 0; k < 3; ++k) {
        pc[k] += p.joints_mm[j][k];
        gc[k] += g.joints_mm[j][k];
        offset_sum[k] += p.joints_mm[j][k] - g.joints_mm[j][k];
      }
      joint_sum[j] += distance(p.joints_mm[j], g.joints_mm[j]);
      ++b.per_joint_count[j];
    }
    if (n == 0) continue;  // a NaN distance never passes the threshold; kept for safety
    offset_count += n;
    for (int k = 0; k < 3; ++k) {
      pc[k] /= static_cast<double>(n);
      gc[k] /= static_cast<double>(n);
    }
    centre_sum += distance(pc, gc);
    double shape = 0.0;
    for (std::size_t j = 0; j < joints; ++j) {
      if (!visible(g, j)) continue;
      shape += distance(
          {p.joints_mm[j][0] - pc[0], p.joints_mm[j][1] - pc[1], p.joints_mm[j][2] - pc[2]},
          {g.joints_mm[j][0] - gc[0], g.joints_mm[j][1] - gc[1], g.joints_mm[j][2] - gc[2]});
    }
    centred_sum += shape / static_cast<double>(n);
    ++b.matched;
    if (joints == kPanoptic15Joints) {
      for (std::size_t w = 0; w < pairs.size(); ++w) {
        const Pair& q = pairs[w];
        if (!visible(g, q.left) || !visible(g, q.right)) continue;
        pred_width[w] += distance(p.joints_mm[q.left], p.joints_mm[q.right]);
        gt_width[w] += distance(g.joints_mm[q.left], g.joints_mm[q.right]);
        ++width_count[w];
      }
    }
  }
  const double m = static_cast<double>(b.matched);
  b.centre_error_mm = b.matched ? centre_sum / m : kNaN;
  b.centred_mpjpe_mm = b.matched ? centred_sum / m : kNaN;
  for (int k = 0; k < 3; ++k)
    b.mean_offset_mm[k] = offset_count ? offset_sum[k] / static_cast<double>(offset_count) : kNaN;
  b.per_joint_mm.resize(joints);
  for (std::size_t j = 0; j < joints; ++j)
    b.per_joint_mm[j] =
        b.per_joint_count[j] ? joint_sum[j] / static_cast<double>(b.per_joint_count[j]) : kNaN;
  if (joints == kPanoptic15Joints) {
    for (std::size_t w = 0; w < pairs.size(); ++w) {
      WidthResult r;
      r.name = pairs[w].name;
      r.count = width_count[w];
      const double c = static_cast<double>(r.count);
      r.pred_mm = r.count ? pred_width[w] / c : kNaN;
      r.gt_mm = r.count ? gt_width[w] / c : kNaN;
      r.ratio = r.count && r.gt_mm > 0 ? r.pred_mm / r.gt_mm : kNaN;
      b.widths.push_back(r);
    }
  }
  return b;
}

}  // namespace mvpd::evaluation
