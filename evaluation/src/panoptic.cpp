// Panoptic.evaluate of sail-sg/mvp (lib/dataset/panoptic.py), rule for rule. Every floating-point
// operation is the one numpy performs, in numpy's order, so results are bit-identical.
#include "mvpd/evaluation/panoptic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <string>

#include "mvpd/evaluation/numpy_sum.hpp"

namespace mvpd::evaluation {
namespace {

std::string place(std::size_t frame_index, const Frame& frame) {
  return "frame " + std::to_string(frame_index) + " (\"frame\": " + std::to_string(frame.frame) +
         ")";
}

}  // namespace

// mean_{j visible} ||pose[j] - gt[j]||: np.mean(np.sqrt(np.sum((pose[vis, 0:3] - gt[vis]) ** 2,
// axis=-1))). The 3-term sum is sequential in numpy (fewer than 8 elements); the mean over the
// visible joints is pairwise.
double mean_visible_distance(const PredRow& pose, const GtPerson& gt,
                             std::vector<double>& scratch) {
  scratch.clear();
  for (std::size_t j = 0; j < gt.joints_mm.size(); ++j) {
    if (!gt.visible.empty() && gt.visible[j] == 0) continue;
    const double dx = pose.joints_mm[j][0] - gt.joints_mm[j][0];
    const double dy = pose.joints_mm[j][1] - gt.joints_mm[j][1];
    const double dz = pose.joints_mm[j][2] - gt.joints_mm[j][2];
    scratch.push_back(std::sqrt((dx * dx + dy * dy) + dz * dz));
  }
  return numpy_mean(scratch);
}

Result<std::vector<EvalEntry>> build_eval_list(const std::vector<Frame>& frames,
                                               std::size_t* total_gt) {
  std::vector<EvalEntry> entries;
  std::size_t gt_count = 0;
  std::vector<double> scratch;
  std::vector<const GtPerson*> persons;
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const Frame& frame = frames[fi];
    persons.clear();
    for (const GtPerson& g : frame.gt) {
      if (!g.present()) continue;
      if (!g.visible.empty() && g.visible.size() != g.joints_mm.size()) {
        return make_error(ErrorCode::kInvalidInput,
                          place(fi, frame) + ": a GT person has " +
                              std::to_string(g.joints_mm.size()) + " joints but " +
                              std::to_string(g.visible.size()) + " visibility flags");
      }
      persons.push_back(&g);
    }
    // Frames without GT are skipped with `continue`: their rows are neither TP nor FP.
    if (persons.empty()) continue;
    const std::size_t joints = persons.front()->joints_mm.size();
    for (const GtPerson* g : persons) {
      if (g->joints_mm.size() != joints) {
        return make_error(ErrorCode::kInvalidInput,
                          place(fi, frame) + ": GT persons have different joint counts (" +
                              std::to_string(joints) + " and " +
                              std::to_string(g->joints_mm.size()) + ")");
      }
    }
    for (std::size_t r = 0; r < frame.pred.size(); ++r) {
      const PredRow& pose = frame.pred[r];
      if (!pose.kept()) continue;
      if (pose.joints_mm.size() != joints) {
        return make_error(ErrorCode::kInvalidInput,
                          place(fi, frame) + ", pred row " + std::to_string(r) + ": " +
                              std::to_string(pose.joints_mm.size()) +
                              " joints, but the GT persons have " + std::to_string(joints));
      }
      // np.argmin / np.min: the first minimum; a NaN (GT without visible joints) propagates and
      // its first occurrence wins.
      std::size_t best = 0;
      double best_value = 0.0;
      for (std::size_t g = 0; g < persons.size(); ++g) {
        const double d = mean_visible_distance(pose, *persons[g], scratch);
        if (g == 0 || (std::isnan(d) && !std::isnan(best_value)) ||
            (!std::isnan(best_value) && d < best_value)) {
          best = g;
          best_value = d;
        }
      }
      EvalEntry entry;
      entry.mpjpe_mm = best_value;
      entry.score = pose.score;
      entry.gt_id = static_cast<std::int64_t>(gt_count + best);
      entry.frame_index = fi;
      entry.row = r;
      entries.push_back(entry);
    }
    gt_count += persons.size();
  }
  if (total_gt) *total_gt = gt_count;
  return entries;
}

std::vector<std::size_t> sort_by_score(const std::vector<EvalEntry>& entries) {
  std::vector<std::size_t> order(entries.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Python's sort(reverse=True) is stable: equal scores keep their insertion order.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return entries[a].score > entries[b].score;
  });
  return order;
}

ThresholdResult average_precision(const std::vector<EvalEntry>& entries,
                                  const std::vector<std::size_t>& order, std::size_t total_gt,
                                  double threshold_mm) {
  const std::size_t n = order.size();
  ThresholdResult result;
  result.threshold_mm = threshold_mm;
  std::vector<double> recall(n), precise(n);
  std::set<std::int64_t> claimed;
  double tp = 0.0, fp = 0.0;  // np.cumsum of 0/1 arrays: exact integers
  const double gt_denominator = static_cast<double>(total_gt) + 1e-5;
  for (std::size_t i = 0; i < n; ++i) {
    const EvalEntry& e = entries[order[i]];
    if (e.mpjpe_mm < threshold_mm && claimed.count(e.gt_id) == 0) {
      tp += 1.0;
      claimed.insert(e.gt_id);
      ++result.true_positives;
    } else {
      fp += 1.0;
      ++result.false_positives;
    }
    recall[i] = tp / gt_denominator;
    precise[i] = tp / ((tp + fp) + 1e-5);
  }
  // for n in range(N - 2, -1, -1): precise[n] = max(precise[n], precise[n + 1])
  for (std::size_t k = n; k-- > 1;) {
    if (precise[k] > precise[k - 1]) precise[k - 1] = precise[k];
  }
  // Padded curves: precise = [0, *precise, 0], recall = [0, *recall, 1].
  std::vector<double> p(n + 2, 0.0), r(n + 2, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    p[i + 1] = precise[i];
    r[i + 1] = recall[i];
  }
  r[n + 1] = 1.0;
  // ap = np.sum((recall[idx + 1] - recall[idx]) * precise[idx + 1]) over the recall changes; the
  // products go through numpy's pairwise sum, including the final zero-precision step.
  std::vector<double> terms;
  for (std::size_t i = 0; i + 1 < r.size(); ++i) {
    if (r[i + 1] != r[i]) terms.push_back((r[i + 1] - r[i]) * p[i + 1]);
  }
  result.ap = numpy_sum(terms);
  result.recall = r[n];  // recall[-2]: the last real recall, 0 when nothing was kept
  return result;
}

double matched_mpjpe(const std::vector<EvalEntry>& entries, const std::vector<std::size_t>& order,
                     double threshold_mm, std::size_t* matched) {
  std::set<std::int64_t> claimed;
  std::vector<double> mpjpes;
  for (std::size_t i : order) {
    const EvalEntry& e = entries[i];
    if (e.mpjpe_mm < threshold_mm && claimed.count(e.gt_id) == 0) {
      mpjpes.push_back(e.mpjpe_mm);
      claimed.insert(e.gt_id);
    }
  }
  if (matched) *matched = mpjpes.size();
  if (mpjpes.empty()) return std::numeric_limits<double>::infinity();
  return numpy_mean(mpjpes);
}

double recall_at(const std::vector<EvalEntry>& entries, std::size_t total_gt, double threshold_mm) {
  std::set<std::int64_t> ids;
  for (const EvalEntry& e : entries) {
    if (e.mpjpe_mm < threshold_mm) ids.insert(e.gt_id);
  }
  return static_cast<double>(ids.size()) / static_cast<double>(total_gt);
}

Result<PanopticMetrics> evaluate_panoptic(const std::vector<Frame>& frames,
                                          const PanopticOptions& options) {
  PanopticMetrics m;
  MVPD_ASSIGN_OR_RETURN(m.entries, build_eval_list(frames, &m.total_gt));
  if (m.total_gt == 0) {
    return make_error(ErrorCode::kInvalidInput,
                      "no frame has a ground-truth person, so AP and recall are undefined");
  }
  m.frames = frames.size();
  for (const Frame& f : frames) {
    const bool has_gt =
        std::any_of(f.gt.begin(), f.gt.end(), [](const GtPerson& g) { return g.present(); });
    if (!has_gt) {
      ++m.frames_without_gt;
      continue;
    }
    for (const PredRow& p : f.pred) (p.kept() ? m.kept_rows : m.dropped_rows) += 1;
  }
  m.sorted_order = sort_by_score(m.entries);
  for (double t : options.thresholds_mm) {
    m.thresholds.push_back(average_precision(m.entries, m.sorted_order, m.total_gt, t));
  }
  m.mpjpe_mm =
      matched_mpjpe(m.entries, m.sorted_order, options.mpjpe_threshold_mm, &m.mpjpe_matched);
  m.recall_threshold_mm = options.recall_threshold_mm;
  m.recall_500mm = recall_at(m.entries, m.total_gt, options.recall_threshold_mm);
  return m;
}

}  // namespace mvpd::evaluation
