// CLEAR MOT, IDF1 and jitter in 3D (tracking.hpp; rules in docs/evaluation.md). The per-frame
// matching follows the MOTChallenge devkit's clearMOT: correspondences of the previous frame are
// kept while still within the threshold, the rest are assigned by a minimum-cost assignment, and
// a mismatch is a matched pred id that differs from the GT's last matched one.
#include "mvpd/evaluation/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <utility>

#include "mvpd/evaluation/panoptic.hpp"

#include "mvpd/base/assignment.hpp"

namespace mvpd::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string gt_place(std::size_t fi, std::size_t k) {
  return "frames[" + std::to_string(fi) + "].gt[" + std::to_string(k) + "]";
}
std::string pred_place(std::size_t fi, std::size_t r) {
  return "frames[" + std::to_string(fi) + "].pred[" + std::to_string(r) + "]";
}

Error bad(const std::string& message) {
  return make_error(ErrorCode::kInvalidInput, message);
}

// What one frame contributes: its present GT persons and kept rows, and their distances.
struct FrameView {
  std::vector<std::size_t> gts;                    // indices into frame.gt (present persons)
  std::vector<std::size_t> preds;                  // indices into frame.pred (kept rows)
  std::vector<double> dist;                        // gts.size() x preds.size(), row-major
  std::map<std::int64_t, std::size_t> gt_by_id;    // GT id -> position in gts
  std::map<std::int64_t, std::size_t> pred_by_id;  // pred id -> position in preds (tracked)
  std::vector<int> match;                          // per position in gts: position in preds or -1

  double d(std::size_t a, std::size_t b) const { return dist[a * preds.size() + b]; }
};

Result<std::vector<FrameView>> build_views(const std::vector<Frame>& frames,
                                           const TrackingOptions& options) {
  std::vector<FrameView> views(frames.size());
  std::vector<double> scratch;
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const Frame& frame = frames[fi];
    // Velocities and "the previous frame" only mean something in temporal order.
    if (fi > 0 && frame.frame <= frames[fi - 1].frame) {
      return bad("frames[" + std::to_string(fi) + "]: \"frame\" " + std::to_string(frame.frame) +
                 " does not follow " + std::to_string(frames[fi - 1].frame) +
                 " of the entry before; the tracking metrics need the frames in temporal order");
    }
    FrameView& v = views[fi];
    for (std::size_t k = 0; k < frame.gt.size(); ++k) {
      const GtPerson& g = frame.gt[k];
      if (!g.present()) continue;
      if (!g.has_id()) {
        return bad(gt_place(fi, k) +
                   ": has no \"id\"; the tracking metrics need an identity on every ground-truth "
                   "person");
      }
      if (!v.gts.empty() && g.joints_mm.size() != frame.gt[v.gts.front()].joints_mm.size()) {
        return bad(gt_place(fi, k) + ": " + std::to_string(g.joints_mm.size()) + " joints, but " +
                   gt_place(fi, v.gts.front()) + " has " +
                   std::to_string(frame.gt[v.gts.front()].joints_mm.size()));
      }
      const auto [it, fresh] = v.gt_by_id.emplace(g.id, v.gts.size());
      if (!fresh) {
        return bad(gt_place(fi, k) + ": id " + std::to_string(g.id) + " is also " +
                   gt_place(fi, v.gts[it->second]) + "'s; a person has one id per frame");
      }
      v.gts.push_back(k);
    }
    for (std::size_t r = 0; r < frame.pred.size(); ++r) {
      const PredRow& p = frame.pred[r];
      if (!p.kept()) continue;
      if (!v.gts.empty() && p.joints_mm.size() != frame.gt[v.gts.front()].joints_mm.size()) {
        return bad(pred_place(fi, r) + ": " + std::to_string(p.joints_mm.size()) +
                   " joints, but the GT persons have " +
                   std::to_string(frame.gt[v.gts.front()].joints_mm.size()));
      }
      if (!options.untracked_predictions) {
        if (!p.tracked()) {
          return bad(pred_place(fi, r) +
                     ": has no track id (\"id\" absent or 0), so the predictions are not tracked; "
                     "tracking metrics need the tracker's ids on every kept prediction (mvpctl "
                     "eval --tracking "
                     "--raw-predictions measures an untracked stream)");
        }
        const auto [it, fresh] = v.pred_by_id.emplace(p.id, v.preds.size());
        if (!fresh) {
          return bad(pred_place(fi, r) + ": id " + std::to_string(p.id) + " is also " +
                     pred_place(fi, v.preds[it->second]) + "'s; a track has one pose per frame");
        }
      }
      v.preds.push_back(r);
    }
    v.dist.resize(v.gts.size() * v.preds.size());
    for (std::size_t a = 0; a < v.gts.size(); ++a) {
      const GtPerson& g = frame.gt[v.gts[a]];
      if (!g.visible.empty() && g.visible.size() != g.joints_mm.size()) {
        return bad(gt_place(fi, v.gts[a]) + ": " + std::to_string(g.joints_mm.size()) +
                   " joints but " + std::to_string(g.visible.size()) + " visibility flags");
      }
      for (std::size_t b = 0; b < v.preds.size(); ++b) {
        v.dist[a * v.preds.size() + b] = mean_visible_distance(frame.pred[v.preds[b]], g, scratch);
      }
    }
    v.match.assign(v.gts.size(), -1);
  }
  return views;
}

// Within the threshold: strict, as Recall@500; a NaN distance (no visible joint) never matches.
bool within(double d, double threshold) {
  return d < threshold;
}

// The GT and prediction track ids over the whole sequence, each with a dense index.
struct TrackIds {
  std::map<std::int64_t, std::size_t> gt, pred;  // id -> dense index
};

// Persons and tracks counted over all frames (m.gt_persons, pred_persons, gt_tracks, pred_tracks).
TrackIds count_persons_and_tracks(const std::vector<FrameView>& views, TrackingMetrics& m) {
  TrackIds ids;
  for (const FrameView& v : views) {
    m.gt_persons += v.gts.size();
    m.pred_persons += v.preds.size();
    for (const auto& [id, a] : v.gt_by_id) ids.gt.emplace(id, ids.gt.size());
    for (const auto& [id, b] : v.pred_by_id) ids.pred.emplace(id, ids.pred.size());
  }
  m.gt_tracks = ids.gt.size();
  m.pred_tracks = ids.pred.size();
  return ids;
}

// What CLEAR MOT carries from one frame to the next.
struct MotState {
  struct FragState {
    bool ever_tracked = false;
    bool in_gap = false;
  };
  std::map<std::int64_t, std::int64_t> previous;      // GT id -> pred id, previous frame
  std::map<std::int64_t, std::int64_t> last_matched;  // GT id -> pred id, last frame it matched
  std::map<std::int64_t, FragState> frag;
  double distance_sum = 0.0;
  std::vector<double> cost;  // scratch of the assignment
};

// Step 1: a correspondence of the previous frame stays while both exist and are within the
// threshold, even if another pairing would be closer (that is what makes it a track).
void carry_correspondences(const Frame& frame, FrameView& v, const MotState& state, double t,
                           std::vector<char>& pred_used, std::vector<char>& carried) {
  for (std::size_t a = 0; a < v.gts.size(); ++a) {
    const auto prev = state.previous.find(frame.gt[v.gts[a]].id);
    if (prev == state.previous.end()) continue;
    const auto b = v.pred_by_id.find(prev->second);
    if (b == v.pred_by_id.end() || pred_used[b->second]) continue;
    if (!within(v.d(a, b->second), t)) continue;
    v.match[a] = static_cast<int>(b->second);
    pred_used[b->second] = 1;
    carried[a] = 1;
  }
}

// Step 2: the rest by minimum total distance among the pairs within the threshold. A pair
// outside costs more than all inside pairs together, so the assignment first maximises the
// number of correspondences, then minimises their distance; outside pairs are dropped.
void assign_the_rest(FrameView& v, double t, std::vector<double>& cost,
                     std::vector<char>& pred_used) {
  std::vector<std::size_t> rows, cols;
  for (std::size_t a = 0; a < v.gts.size(); ++a)
    if (v.match[a] < 0) rows.push_back(a);
  for (std::size_t b = 0; b < v.preds.size(); ++b)
    if (!pred_used[b]) cols.push_back(b);
  if (rows.empty() || cols.empty()) return;
  const double outside = t * static_cast<double>(std::min(rows.size(), cols.size()) + 1) + 1.0;
  cost.assign(rows.size() * cols.size(), outside);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < cols.size(); ++j) {
      const double d = v.d(rows[i], cols[j]);
      if (within(d, t)) cost[i * cols.size() + j] = d;
    }
  }
  for (const auto& [i, j] :
       linear_sum_assignment(cost, static_cast<int>(rows.size()), static_cast<int>(cols.size()))) {
    const std::size_t a = rows[static_cast<std::size_t>(i)];
    const std::size_t b = cols[static_cast<std::size_t>(j)];
    if (!within(v.d(a, b), t)) continue;
    v.match[a] = static_cast<int>(b);
    pred_used[b] = 1;
  }
}

// Step 3: misses, fragmentations, matches, identity switches and false positives of the frame.
void count_frame(std::size_t fi, const Frame& frame, const FrameView& v,
                 const std::vector<char>& pred_used, const std::vector<char>& carried,
                 MotState& state, TrackingMetrics& m) {
  std::map<std::int64_t, std::int64_t> current;
  for (std::size_t a = 0; a < v.gts.size(); ++a) {
    const std::int64_t gid = frame.gt[v.gts[a]].id;
    MotState::FragState& frag = state.frag[gid];
    if (v.match[a] < 0) {
      ++m.misses;
      if (frag.ever_tracked) frag.in_gap = true;
      continue;
    }
    if (frag.in_gap) ++m.fragmentations;  // tracked again after an interruption
    frag.ever_tracked = true;
    frag.in_gap = false;
    const std::size_t b = static_cast<std::size_t>(v.match[a]);
    TrackingMatch match;
    match.frame_index = fi;
    match.gt = v.gts[a];
    match.row = v.preds[b];
    match.distance_mm = v.d(a, b);
    match.carried = carried[a] != 0;
    ++m.matches;
    state.distance_sum += match.distance_mm;
    if (m.identities) {
      const std::int64_t pid = frame.pred[v.preds[b]].id;
      const auto last = state.last_matched.find(gid);
      if (last != state.last_matched.end() && last->second != pid) {
        match.id_switch = true;
        ++m.id_switches;
      }
      state.last_matched[gid] = pid;
      current[gid] = pid;
    }
    m.match_list.push_back(match);
  }
  for (std::size_t b = 0; b < v.preds.size(); ++b)
    if (!pred_used[b]) ++m.false_positives;
  state.previous = std::move(current);
}

// CLEAR MOT, frame by frame: fills every view's match and the counts, matches and MOTP of `m`.
void clear_mot(const std::vector<Frame>& frames, std::vector<FrameView>& views, double t,
               TrackingMetrics& m) {
  MotState state;
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    FrameView& v = views[fi];
    std::vector<char> pred_used(v.preds.size(), 0);
    std::vector<char> carried(v.gts.size(), 0);
    if (m.identities) carry_correspondences(frames[fi], v, state, t, pred_used, carried);
    assign_the_rest(v, t, state.cost, pred_used);
    count_frame(fi, frames[fi], v, pred_used, carried, state, m);
  }
  m.motp_mm = m.matches ? state.distance_sum / static_cast<double>(m.matches) : kNaN;
}

// Identity metrics: IDTP of a (GT track, pred track) pair = frames where both exist within the
// threshold; one global assignment of GT tracks to pred tracks maximises the summed IDTP. MOTA
// too, which needs identities for its switches; all NaN for untracked predictions.
void identity_metrics(const std::vector<Frame>& frames, const std::vector<FrameView>& views,
                      double t, const TrackIds& ids, TrackingMetrics& m) {
  if (!m.identities) {
    m.mota = m.idf1 = m.idp = m.idr = kNaN;
    return;
  }
  m.mota = 1.0 - static_cast<double>(m.misses + m.false_positives + m.id_switches) /
                     static_cast<double>(m.gt_persons);
  const std::size_t gn = ids.gt.size(), pn = ids.pred.size();
  std::vector<double> together(gn * pn, 0.0);
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const FrameView& v = views[fi];
    for (std::size_t a = 0; a < v.gts.size(); ++a) {
      const std::size_t gi = ids.gt.at(frames[fi].gt[v.gts[a]].id);
      for (std::size_t b = 0; b < v.preds.size(); ++b) {
        if (!within(v.d(a, b), t)) continue;
        together[gi * pn + ids.pred.at(frames[fi].pred[v.preds[b]].id)] += 1.0;
      }
    }
  }
  if (gn > 0 && pn > 0) {
    std::vector<double> negated(together.size());
    for (std::size_t i = 0; i < together.size(); ++i) negated[i] = -together[i];
    for (const auto& [i, j] :
         linear_sum_assignment(negated, static_cast<int>(gn), static_cast<int>(pn))) {
      m.idtp += static_cast<std::size_t>(
          together[static_cast<std::size_t>(i) * pn + static_cast<std::size_t>(j)]);
    }
  }
  m.idfn = m.gt_persons - m.idtp;
  m.idfp = m.pred_persons - m.idtp;
  m.idf1 = 2.0 * static_cast<double>(m.idtp) / static_cast<double>(m.gt_persons + m.pred_persons);
  m.idp = m.pred_persons ? static_cast<double>(m.idtp) / static_cast<double>(m.pred_persons) : kNaN;
  m.idr = static_cast<double>(m.idtp) / static_cast<double>(m.gt_persons);
}

// Jitter: second differences over three adjacent, evenly spaced entries.
void jitter(const std::vector<Frame>& frames, const std::vector<FrameView>& views,
            TrackingMetrics& m) {
  double error_sum = 0.0, pred_sum = 0.0, gt_sum = 0.0;
  for (std::size_t fi = 1; fi + 1 < frames.size(); ++fi) {
    const std::int64_t h = frames[fi].frame - frames[fi - 1].frame;
    if (frames[fi + 1].frame - frames[fi].frame != h) continue;
    const double h2 = static_cast<double>(h) * static_cast<double>(h);
    const FrameView& v = views[fi];
    for (std::size_t a = 0; a < v.gts.size(); ++a) {
      if (v.match[a] < 0) continue;
      const std::int64_t gid = frames[fi].gt[v.gts[a]].id;
      const GtPerson* g[3];
      const PredRow* p[3];
      bool complete = true;
      for (int k = 0; k < 3 && complete; ++k) {
        const std::size_t f = fi - 1 + static_cast<std::size_t>(k);
        const FrameView& w = views[f];
        const auto it = w.gt_by_id.find(gid);
        if (it == w.gt_by_id.end() || w.match[it->second] < 0) {
          complete = false;
          break;
        }
        g[k] = &frames[f].gt[w.gts[it->second]];
        p[k] = &frames[f].pred[w.preds[static_cast<std::size_t>(w.match[it->second])]];
      }
      if (!complete) continue;
      double err = 0.0, pa = 0.0, ga = 0.0;
      std::size_t joints = 0;
      for (std::size_t j = 0; j < g[1]->joints_mm.size(); ++j) {
        bool visible = true;
        for (int k = 0; k < 3; ++k)
          visible = visible && (g[k]->visible.empty() || g[k]->visible[j]);
        if (!visible) continue;
        double e2 = 0.0, p2 = 0.0, g2 = 0.0;
        for (int c = 0; c < 3; ++c) {
          const double ap =
              (p[2]->joints_mm[j][c] - 2.0 * p[1]->joints_mm[j][c] + p[0]->joints_mm[j][c]) / h2;
          const double ag =
              (g[2]->joints_mm[j][c] - 2.0 * g[1]->joints_mm[j][c] + g[0]->joints_mm[j][c]) / h2;
          e2 += (ap - ag) * (ap - ag);
          p2 += ap * ap;
          g2 += ag * ag;
        }
        err += std::sqrt(e2);
        pa += std::sqrt(p2);
        ga += std::sqrt(g2);
        ++joints;
      }
      if (joints == 0) continue;
      const double n = static_cast<double>(joints);
      error_sum += err / n;
      pred_sum += pa / n;
      gt_sum += ga / n;
      ++m.jitter_triples;
    }
  }
  const double triples = static_cast<double>(m.jitter_triples);
  m.jitter_mm_per_frame2 = m.jitter_triples ? error_sum / triples : kNaN;
  m.pred_accel_mm_per_frame2 = m.jitter_triples ? pred_sum / triples : kNaN;
  m.gt_accel_mm_per_frame2 = m.jitter_triples ? gt_sum / triples : kNaN;
}

}  // namespace

Result<TrackingMetrics> evaluate_tracking(const std::vector<Frame>& frames,
                                          const TrackingOptions& options) {
  const double t = options.threshold_mm;
  if (!(std::isfinite(t) && t > 0 && t <= 1e9)) {
    return bad("the tracking match threshold must be a number of mm in (0, 1e9], got " +
               std::to_string(t));
  }
  MVPD_ASSIGN_OR_RETURN(std::vector<FrameView> views, build_views(frames, options));
  TrackingMetrics m;
  m.threshold_mm = t;
  m.identities = !options.untracked_predictions;
  m.frames = frames.size();
  const TrackIds ids = count_persons_and_tracks(views, m);
  if (m.gt_persons == 0) {
    return bad("no frame has a ground-truth person, so MOTA and IDF1 are undefined");
  }
  clear_mot(frames, views, t, m);
  identity_metrics(frames, views, t, ids, m);
  jitter(frames, views, m);
  return m;
}

}  // namespace mvpd::evaluation
