// The tracking metrics (evaluation/include/mvpd/evaluation/tracking.hpp): the worked example of
// docs/evaluation.md, edge cases, bad input, and a cross-check against a brute-force
// implementation on random sequences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>

#include "builders.hpp"
#include "mvpd/evaluation/input.hpp"
#include "mvpd/evaluation/panoptic.hpp"
#include "mvpd/evaluation/tracking.hpp"

namespace ev = mvpd::evaluation;
using namespace mvpd_eval_test;

namespace {

const std::string kData = std::string(MVPD_SOURCE_DIR) + "/tests/evaluation/data/";

// A one-joint person at p (distances between two of them are plain 3-D distances).
std::vector<Point3> at(double x, double y = 0.0, double z = 1000.0) {
  return {{x, y, z}};
}

GtPerson gt_id(std::vector<Point3> joints, std::int64_t id) {
  GtPerson g = gt(std::move(joints));
  g.id = id;
  return g;
}

PredRow pred_id(std::vector<Point3> joints, std::int64_t id) {
  PredRow p = pred(std::move(joints), 0.9);
  p.id = id;
  return p;
}

Frame frame(std::int64_t label, std::vector<GtPerson> g, std::vector<PredRow> p) {
  Frame f;
  f.frame = label;
  f.gt = std::move(g);
  f.pred = std::move(p);
  return f;
}

}  // namespace

// Catches the document and the code drifting apart on the tracking example: an id switch (B:
// pred 2 -> 3 in frame 3), a fragmentation (A missed in frame 2), a duplicate that step 1 makes a
// false positive although it is closer (frame 4), a never-tracked person (C), a dropped row
// without an id, and the jitter of A's accelerating walk and B's offset change.
TEST(TrackingWorkedExample, DocumentedNumbers) {
  auto input = ev::load_eval_input(kData + "worked_tracking.json");
  ASSERT_TRUE(input.ok()) << input.error().message;
  auto m = ev::evaluate_tracking(input->frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->frames, 6u);
  EXPECT_EQ(m->gt_persons, 13u);
  EXPECT_EQ(m->pred_persons, 12u);
  EXPECT_EQ(m->gt_tracks, 3u);
  EXPECT_EQ(m->pred_tracks, 4u);
  EXPECT_EQ(m->matches, 11u);
  EXPECT_EQ(m->misses, 2u);
  EXPECT_EQ(m->false_positives, 1u);
  EXPECT_EQ(m->id_switches, 1u);
  EXPECT_EQ(m->fragmentations, 1u);
  EXPECT_DOUBLE_EQ(m->mota, 9.0 / 13.0);
  EXPECT_DOUBLE_EQ(m->motp_mm, 670.0 / 11.0);
  EXPECT_EQ(m->idtp, 8u);
  EXPECT_EQ(m->idfp, 4u);
  EXPECT_EQ(m->idfn, 5u);
  EXPECT_DOUBLE_EQ(m->idf1, 16.0 / 25.0);
  EXPECT_DOUBLE_EQ(m->idp, 8.0 / 12.0);
  EXPECT_DOUBLE_EQ(m->idr, 8.0 / 13.0);
  EXPECT_EQ(m->jitter_triples, 5u);
  EXPECT_DOUBLE_EQ(m->jitter_mm_per_frame2, 160.0 / 5.0);
  EXPECT_DOUBLE_EQ(m->pred_accel_mm_per_frame2, 180.0 / 5.0);
  EXPECT_DOUBLE_EQ(m->gt_accel_mm_per_frame2, 100.0 / 5.0);
  // The rounded values the document prints.
  EXPECT_NEAR(100 * m->mota, 69.23, 0.005);
  EXPECT_NEAR(m->motp_mm, 60.91, 0.005);
  EXPECT_NEAR(100 * m->idf1, 64.00, 0.005);

  // The individual decisions the document walks through.
  ASSERT_EQ(m->match_list.size(), 11u);
  int switches = 0;
  for (const ev::TrackingMatch& x : m->match_list) {
    const std::int64_t gid = input->frames[x.frame_index].gt[x.gt].id;
    const std::int64_t pid = input->frames[x.frame_index].pred[x.row].id;
    if (x.id_switch) {
      ++switches;
      EXPECT_EQ(x.frame_index, 3u);
      EXPECT_EQ(gid, 1);
      EXPECT_EQ(pid, 3);
      EXPECT_FALSE(x.carried);  // pred 2 is gone: step 2 assigned pred 3
    }
    if (x.frame_index == 4 && gid == 1) {
      EXPECT_EQ(pid, 3) << "step 1 must keep pred 3 (50 mm) over the closer pred 4 (5 mm)";
      EXPECT_TRUE(x.carried);
    }
  }
  EXPECT_EQ(switches, 1);
}

// Catches the raw mode carrying correspondences or inventing identities: without ids frame 4
// matches B to the closer pred 4 (5 mm), and every identity value is NaN.
TEST(TrackingWorkedExample, RawPredictions) {
  auto input = ev::load_eval_input(kData + "worked_tracking.json");
  ASSERT_TRUE(input.ok()) << input.error().message;
  for (ev::Frame& f : input->frames) {
    for (ev::PredRow& p : f.pred) p.id = 0;
  }
  ev::TrackingOptions o;
  EXPECT_FALSE(ev::evaluate_tracking(input->frames, o).ok());  // ids required by default
  o.untracked_predictions = true;
  auto m = ev::evaluate_tracking(input->frames, o);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_FALSE(m->identities);
  EXPECT_EQ(m->matches, 11u);
  EXPECT_EQ(m->false_positives, 1u);
  EXPECT_EQ(m->misses, 2u);
  EXPECT_EQ(m->fragmentations, 1u);
  EXPECT_EQ(m->id_switches, 0u);
  EXPECT_EQ(m->pred_tracks, 0u);
  EXPECT_TRUE(std::isnan(m->mota));
  EXPECT_TRUE(std::isnan(m->idf1));
  // B's distances 100, 100, 100, 50, 5, 50 instead of ..., 50, 50, 50.
  EXPECT_DOUBLE_EQ(m->motp_mm, (220.0 + 405.0) / 11.0);
  // B's offsets (60,80) x3, (30,40), (3,4), (30,40): second differences 0, |(-30,-40)| = 50,
  // |(3,4)| = 5, |(54,72)| = 90 at frames 1..4; A's 60 at frame 4.
  EXPECT_EQ(m->jitter_triples, 5u);
  EXPECT_DOUBLE_EQ(m->jitter_mm_per_frame2, (60.0 + 0.0 + 50.0 + 5.0 + 90.0) / 5.0);
}

// Catches crashes or wrong denominators on frames without anyone in them: they add nothing, but
// split the jitter triples and the "previous frame" (a correspondence is not carried over an
// empty frame, but the GT's last matched id still is, so a new pred id after it is a switch).
TEST(Tracking, EmptyFramesInBetween) {
  std::vector<Frame> frames{frame(0, {gt_id(at(0), 0)}, {pred_id(at(10), 5)}), frame(1, {}, {}),
                            frame(2, {gt_id(at(0), 0)}, {pred_id(at(10), 6)})};
  auto m = ev::evaluate_tracking(frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->gt_persons, 2u);
  EXPECT_EQ(m->matches, 2u);
  EXPECT_EQ(m->id_switches, 1u);
  EXPECT_EQ(m->fragmentations, 0u);  // the GT was absent, not missed
  EXPECT_EQ(m->jitter_triples, 0u);
  EXPECT_TRUE(std::isnan(m->jitter_mm_per_frame2));
  EXPECT_DOUBLE_EQ(m->mota, 0.5);
  EXPECT_DOUBLE_EQ(m->idf1, 2.0 * 1.0 / 4.0);
}

// Catches a division by zero or a non-zero score without predictions: everything is a miss,
// MOTA 0, IDF1 0, MOTP and IDP undefined.
TEST(Tracking, NoPredictions) {
  std::vector<Frame> frames{frame(0, {gt_id(at(0), 0), gt_id(at(2000), 1)}, {}),
                            frame(1, {gt_id(at(0), 0)}, {})};
  auto m = ev::evaluate_tracking(frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->misses, 3u);
  EXPECT_EQ(m->matches, 0u);
  EXPECT_EQ(m->mota, 0.0);
  EXPECT_EQ(m->idf1, 0.0);
  EXPECT_EQ(m->idr, 0.0);
  EXPECT_TRUE(std::isnan(m->motp_mm));
  EXPECT_TRUE(std::isnan(m->idp));
  EXPECT_EQ(m->pred_tracks, 0u);
}

// Catches a perfect tracker scored below 1: exact poses with stable ids, a person leaving and
// re-entering (absent, not missed), crossing paths.
TEST(Tracking, AllMatchedIsPerfect) {
  std::vector<Frame> frames;
  for (int t = 0; t < 10; ++t) {
    std::vector<GtPerson> g{gt_id(at(100.0 * t), 3), gt_id(at(900.0 - 100.0 * t, 50), 4)};
    std::vector<PredRow> p{pred_id(at(100.0 * t), 7), pred_id(at(900.0 - 100.0 * t, 50), 8)};
    if (t >= 4 && t <= 5) {  // person 4 leaves the volume for two frames
      g.pop_back();
      p.pop_back();
    }
    frames.push_back(frame(t, g, p));
  }
  auto m = ev::evaluate_tracking(frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->mota, 1.0);
  EXPECT_EQ(m->idf1, 1.0);
  EXPECT_EQ(m->idp, 1.0);
  EXPECT_EQ(m->idr, 1.0);
  EXPECT_EQ(m->motp_mm, 0.0);
  EXPECT_EQ(m->id_switches, 0u);
  EXPECT_EQ(m->fragmentations, 0u);
  EXPECT_EQ(m->jitter_mm_per_frame2, 0.0);
  EXPECT_EQ(m->jitter_triples, 8u + 4u);  // person 3: t = 1..8; person 4: t = 1, 2, 7, 8
}

// Catches a non-strict or off-by-one threshold: 500 mm exactly is not a match (as Recall@500:
// d < 500), 499.99 is; and --recall-mm style thresholds move the boundary.
TEST(Tracking, ThresholdBoundary) {
  auto run = [](double dx, double threshold) {
    std::vector<Frame> frames{frame(0, {gt_id(at(0), 0)}, {pred_id(at(dx), 1)})};
    ev::TrackingOptions o;
    o.threshold_mm = threshold;
    auto m = ev::evaluate_tracking(frames, o);
    EXPECT_TRUE(m.ok());
    return m->matches;
  };
  EXPECT_EQ(run(500.0, 500.0), 0u);
  EXPECT_EQ(run(499.99, 500.0), 1u);
  EXPECT_EQ(run(500.0, 500.01), 1u);
  EXPECT_EQ(run(100.0, 100.0), 0u);
  // Pythagorean: (300, 400, 0) is exactly 500 mm.
  std::vector<Frame> frames{frame(0, {gt_id(at(0), 0)}, {pred_id(at(300, 400), 1)})};
  auto m = ev::evaluate_tracking(frames);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->misses, 1u);
  EXPECT_EQ(m->false_positives, 1u);
  EXPECT_EQ(m->idtp, 0u);  // IDF1 uses the same strict threshold
  ev::TrackingOptions bad;
  bad.threshold_mm = 0.0;
  EXPECT_FALSE(ev::evaluate_tracking(frames, bad).ok());
  bad.threshold_mm = std::nan("");
  EXPECT_FALSE(ev::evaluate_tracking(frames, bad).ok());
}

// Catches joints invisible in the GT counting in the distance, and a GT without any visible joint
// matching (its distance is NaN): it is a miss.
TEST(Tracking, VisibilityAndNaN) {
  GtPerson g = gt_id({{0, 0, 0}, {0, 0, 100}}, 0);
  g.visible = {1, 0};
  PredRow p = pred_id({{30, 40, 0}, {5000, 0, 100}}, 1);  // joint 1 far off but invisible
  std::vector<Frame> frames{frame(0, {g}, {p})};
  auto m = ev::evaluate_tracking(frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->matches, 1u);
  EXPECT_EQ(m->motp_mm, 50.0);
  frames[0].gt[0].visible = {0, 0};
  m = ev::evaluate_tracking(frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->matches, 0u);
  EXPECT_EQ(m->misses, 1u);
}

// Catches jitter computed on unevenly spaced or wrongly scaled frames: with labels 0, 2, 4 the
// second difference is divided by h^2 = 4; with labels 0, 1, 3 no triple counts.
TEST(Tracking, JitterUsesTheFrameLabels) {
  auto seq = [](std::int64_t t1, std::int64_t t2) {
    return std::vector<Frame>{frame(0, {gt_id(at(0), 0)}, {pred_id(at(0), 1)}),
                              frame(t1, {gt_id(at(0), 0)}, {pred_id(at(40), 1)}),
                              frame(t2, {gt_id(at(0), 0)}, {pred_id(at(0), 1)})};
  };
  auto m = ev::evaluate_tracking(seq(2, 4));
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->jitter_triples, 1u);
  EXPECT_EQ(m->jitter_mm_per_frame2, 80.0 / 4.0);
  EXPECT_EQ(m->pred_accel_mm_per_frame2, 20.0);
  EXPECT_EQ(m->gt_accel_mm_per_frame2, 0.0);
  m = ev::evaluate_tracking(seq(1, 3));
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->jitter_triples, 0u);
}

struct TrackingBadCase {
  const char* name;
  std::vector<Frame> frames;
  bool untracked;
  const char* expected;
};

// Catches bad input evaluated anyway, or refused without saying where.
TEST(Tracking, BadInputIsRefusedWithItsPlace) {
  const std::vector<TrackingBadCase> cases{
      {"gt without id",
       {frame(0, {gt_id(at(0), 0)}, {}), frame(1, {gt(at(0))}, {})},
       false,
       "frames[1].gt[0]: has no \"id\""},
      {"gt without id, raw mode", {frame(0, {gt(at(0))}, {})}, true, "frames[0].gt[0]: has no"},
      {"pred without id",
       {frame(0, {gt_id(at(0), 0)}, {pred_id(at(0), 1), pred(at(0), 0.5)})},
       false,
       "frames[0].pred[1]: has no track id"},
      {"duplicate gt id",
       {frame(0, {gt_id(at(0), 4), gt_id(at(900), 4)}, {})},
       false,
       "frames[0].gt[1]: id 4 is also frames[0].gt[0]'s"},
      {"duplicate pred id",
       {frame(0, {gt_id(at(0), 0)}, {pred_id(at(0), 2), pred_id(at(900), 2)})},
       false,
       "frames[0].pred[1]: id 2 is also frames[0].pred[0]'s"},
      {"order",
       {frame(3, {gt_id(at(0), 0)}, {}), frame(3, {gt_id(at(0), 0)}, {})},
       false,
       "frames[1]: \"frame\" 3 does not follow 3"},
      {"no gt", {frame(0, {}, {pred_id(at(0), 1)})}, false, "no frame has a ground-truth person"},
  };
  for (const TrackingBadCase& c : cases) {
    ev::TrackingOptions o;
    o.untracked_predictions = c.untracked;
    auto r = ev::evaluate_tracking(c.frames, o);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.error().code, mvpd::ErrorCode::kInvalidInput) << c.name;
    EXPECT_NE(r.error().message.find(c.expected), std::string::npos)
        << c.name << ": " << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
  }
  // A dropped row needs no id, and an untracked row is fine in raw mode.
  std::vector<Frame> ok{frame(0, {gt_id(at(0), 0)}, {pred(at(0), 0.1, -1.0)})};
  EXPECT_TRUE(ev::evaluate_tracking(ok).ok());
  ok[0].pred[0].valid = 0.0;
  ev::TrackingOptions raw;
  raw.untracked_predictions = true;
  EXPECT_TRUE(ev::evaluate_tracking(ok, raw).ok());
}

// Catches ids in the frames file being dropped or accepted out of range: "id" on GT persons and
// predictions, 0 allowed, negative / fractional / above uint32 refused with the place.
TEST(Tracking, IdsInTheFramesFile) {
  auto doc = [](const std::string& gt_id, const std::string& pred_id) {
    return "[{\"gt\": [{" + gt_id + "\"joints_mm\": [[0, 0, 0]]}], \"pred\": [{" + pred_id +
           "\"joints_mm\": [[0, 0, 0]], \"score\": 1, \"valid\": 0}]}]";
  };
  auto r = ev::parse_eval_input(doc("\"id\": 0, ", "\"id\": 4294967295, "), "i.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->frames[0].gt[0].id, 0);
  EXPECT_TRUE(r->frames[0].gt[0].has_id());
  EXPECT_EQ(r->frames[0].pred[0].id, 4294967295);
  r = ev::parse_eval_input(doc("", ""), "i.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->frames[0].gt[0].has_id());
  EXPECT_FALSE(r->frames[0].pred[0].tracked());
  for (const char* bad : {"-1", "1.5", "\"7\"", "4294967296", "null"}) {
    r = ev::parse_eval_input(doc("", std::string("\"id\": ") + bad + ", "), "i.json");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("i.json: frames[0].pred[0].id: expected an integer id"),
              std::string::npos)
        << r.error().message;
    r = ev::parse_eval_input(doc(std::string("\"id\": ") + bad + ", ", ""), "i.json");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("i.json: frames[0].gt[0].id: expected an integer id"),
              std::string::npos)
        << r.error().message;
  }
}

namespace {

// An independent, deliberately naive implementation of the same rules: per-frame assignments by
// enumerating every partial matching (most pairs, then least total distance) and the IDF1
// assignment by enumerating every injective GT-track -> pred-track map.
struct Naive {
  std::size_t matches = 0, fp = 0, fn = 0, idsw = 0, frag = 0, gt = 0, pred = 0, idtp = 0;
  double dsum = 0.0;
};

Naive naive(const std::vector<Frame>& frames, double t) {
  Naive n;
  std::map<std::int64_t, std::int64_t> prev, last;
  std::map<std::int64_t, std::vector<int>> status;  // per GT id: tracked flags over its frames
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> together;
  std::set<std::int64_t> gids, pids;
  for (const Frame& f : frames) {
    const std::size_t ng = f.gt.size(), np = f.pred.size();
    auto dist = [&](std::size_t a, std::size_t b) {
      const auto& g = f.gt[a].joints_mm[0];
      const auto& p = f.pred[b].joints_mm[0];
      return std::sqrt((p[0] - g[0]) * (p[0] - g[0]) + (p[1] - g[1]) * (p[1] - g[1]) +
                       (p[2] - g[2]) * (p[2] - g[2]));
    };
    std::vector<int> match(ng, -1);
    std::vector<char> used(np, 0);
    for (std::size_t a = 0; a < ng; ++a) {
      gids.insert(f.gt[a].id);
      auto it = prev.find(f.gt[a].id);
      if (it == prev.end()) continue;
      for (std::size_t b = 0; b < np; ++b) {
        if (f.pred[b].id == it->second && dist(a, b) < t) {
          match[a] = static_cast<int>(b);
          used[b] = 1;
        }
      }
    }
    // Enumerate all partial matchings of the rest.
    std::vector<int> best = match, cur = match;
    std::size_t best_count = 0;
    double best_sum = 0.0;
    bool have = false;
    std::function<void(std::size_t, std::size_t, double)> rec = [&](std::size_t a,
                                                                    std::size_t count, double sum) {
      if (a == ng) {
        if (!have || count > best_count || (count == best_count && sum < best_sum - 1e-9)) {
          have = true;
          best = cur;
          best_count = count;
          best_sum = sum;
        }
        return;
      }
      if (match[a] >= 0) return rec(a + 1, count, sum);
      rec(a + 1, count, sum);
      for (std::size_t b = 0; b < np; ++b) {
        if (used[b] || dist(a, b) >= t) continue;
        used[b] = 1;
        cur[a] = static_cast<int>(b);
        rec(a + 1, count + 1, sum + dist(a, b));
        cur[a] = -1;
        used[b] = 0;
      }
    };
    rec(0, 0, 0.0);
    std::map<std::int64_t, std::int64_t> now;
    std::size_t matched = 0;
    for (std::size_t a = 0; a < ng; ++a) {
      const std::int64_t g = f.gt[a].id;
      status[g].push_back(best[a] >= 0 ? 1 : 0);
      if (best[a] < 0) continue;
      ++matched;
      const std::int64_t p = f.pred[static_cast<std::size_t>(best[a])].id;
      n.dsum += dist(a, static_cast<std::size_t>(best[a]));
      if (last.count(g) && last[g] != p) ++n.idsw;
      last[g] = p;
      now[g] = p;
    }
    prev = now;
    n.matches += matched;
    n.fn += ng - matched;
    n.fp += np - matched;
    n.gt += ng;
    n.pred += np;
    for (std::size_t a = 0; a < ng; ++a) {
      for (std::size_t b = 0; b < np; ++b) {
        pids.insert(f.pred[b].id);
        if (dist(a, b) < t) ++together[{f.gt[a].id, f.pred[b].id}];
      }
    }
  }
  for (const auto& [g, s] : status) {
    // Count 0 -> 1 transitions after the first 1.
    bool seen = false;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i] && seen && !s[i - 1]) ++n.frag;
      seen = seen || s[i];
    }
  }
  // Every injective map GT track -> pred track or none.
  std::vector<std::int64_t> gl(gids.begin(), gids.end()), pl(pids.begin(), pids.end());
  std::vector<char> taken(pl.size(), 0);
  std::function<std::size_t(std::size_t)> best_id = [&](std::size_t i) -> std::size_t {
    if (i == gl.size()) return 0;
    std::size_t best_here = best_id(i + 1);
    for (std::size_t j = 0; j < pl.size(); ++j) {
      if (taken[j]) continue;
      taken[j] = 1;
      const auto it = together.find({gl[i], pl[j]});
      best_here = std::max(best_here, (it == together.end() ? 0 : it->second) + best_id(i + 1));
      taken[j] = 0;
    }
    return best_here;
  };
  n.idtp = best_id(0);
  return n;
}

}  // namespace

// Catches errors in the assignment-based implementation (a wrong cost for gated pairs, a
// mismatch counted against the wrong id, a missed fragmentation, a greedy IDF1 assignment) by
// comparing with the naive enumeration on 300 random sequences of 3 people, noisy detections
// (some beyond the threshold), dropouts, id changes and false positives.
TEST(Tracking, AgreesWithBruteForceOnRandomSequences) {
  std::size_t total_switches = 0, total_frag = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Frame> frames;
    double x[3] = {0, 400, 800};
    std::int64_t track_of[3] = {1, 2, 3};
    std::int64_t next_id = 4;
    for (int t = 0; t < 12; ++t) {
      Frame f;
      f.frame = t;
      for (int k = 0; k < 3; ++k) {
        x[k] += (u(rng) - 0.5) * 200.0;
        if (u(rng) < 0.1) continue;  // absent this frame
        f.gt.push_back(gt_id(at(x[k], 300.0 * k), k));
        if (u(rng) < 0.2) continue;                               // missed
        if (u(rng) < 0.1) track_of[k] = next_id++;                // the tracker's id changes
        const double r = u(rng) < 0.15 ? 700.0 : 350.0 * u(rng);  // some beyond 500 mm
        const double a = 6.283185307179586 * u(rng);
        f.pred.push_back(
            pred_id(at(x[k] + r * std::cos(a), 300.0 * k + r * std::sin(a)), track_of[k]));
      }
      if (u(rng) < 0.3) f.pred.push_back(pred_id(at(u(rng) * 1500, u(rng) * 900), next_id++));
      std::shuffle(f.pred.begin(), f.pred.end(), rng);
      frames.push_back(std::move(f));
    }
    const Naive n = naive(frames, 500.0);
    if (n.gt == 0) continue;
    auto m = ev::evaluate_tracking(frames);
    ASSERT_TRUE(m.ok()) << m.error().message;
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_EQ(m->matches, n.matches);
    EXPECT_EQ(m->false_positives, n.fp);
    EXPECT_EQ(m->misses, n.fn);
    EXPECT_EQ(m->id_switches, n.idsw);
    EXPECT_EQ(m->fragmentations, n.frag);
    EXPECT_EQ(m->idtp, n.idtp);
    EXPECT_NEAR(m->motp_mm, n.matches ? n.dsum / n.matches : m->motp_mm, 1e-9);
    EXPECT_DOUBLE_EQ(m->mota, 1.0 - static_cast<double>(n.fn + n.fp + n.idsw) / n.gt);
    EXPECT_DOUBLE_EQ(m->idf1, 2.0 * n.idtp / static_cast<double>(n.gt + n.pred));
    total_switches += n.idsw;
    total_frag += n.frag;
  }
  // The generator must exercise the rules it checks.
  EXPECT_GT(total_switches, 50u);
  EXPECT_GT(total_frag, 50u);
}
