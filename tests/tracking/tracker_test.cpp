// The tracker on synthetic walking skeletons with noise: identities (crossing, leaving and
// re-entering, a camera dropping out), duplicates, gaps in time, empty scenes, id rules,
// determinism, smoothing (jitter, lag, bone lengths) and per-joint confidence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "mvpd/tracking/tracker.hpp"
#include "scene.hpp"

using namespace mvpd::tracking;
using namespace mvpd::tracking::testing;

namespace {

Tracker make(const TrackerOptions& o = TrackerOptions{}) {
  auto t = Tracker::create(o);
  EXPECT_TRUE(t.ok());
  return std::move(t).value();
}

// The published track nearest (mean joint distance) to `truth`, or nullptr.
const TrackedPerson* nearest(const std::vector<TrackedPerson>& out,
                             const std::vector<Joint3>& truth, double max_mm = 400) {
  const TrackedPerson* best = nullptr;
  double best_d = max_mm;
  for (const auto& p : out) {
    const double d = mean_joint_distance(p.joints_mm, truth);
    if (d < best_d) best_d = d, best = &p;
  }
  return best;
}

// Mean joint acceleration error (mm/s^2) of a sequence of poses against the truth, by second
// differences over consecutive frames dt apart.
double accel_error(const std::vector<std::vector<Joint3>>& est,
                   const std::vector<std::vector<Joint3>>& truth, double dt) {
  double sum = 0;
  int n = 0;
  for (std::size_t f = 2; f < est.size(); ++f) {
    for (int j = 0; j < kJoints; ++j) {
      double e2 = 0;
      const float Joint3::*axes[] = {&Joint3::x, &Joint3::y, &Joint3::z};
      for (auto ax : axes) {
        const double ae = est[f][j].*ax - 2 * (est[f - 1][j].*ax) + est[f - 2][j].*ax;
        const double at = truth[f][j].*ax - 2 * (truth[f - 1][j].*ax) + truth[f - 2][j].*ax;
        e2 += (ae - at) * (ae - at);
      }
      sum += std::sqrt(e2) / (dt * dt);
      ++n;
    }
  }
  return sum / n;
}

}  // namespace

// ---- basics ---------------------------------------------------------------------------------

// Catches a crash or phantom tracks on empty input, and tracks that never die once the scene
// empties (they must coast, then be deleted).
TEST(Tracker, EmptyScene) {
  Tracker t = make();
  for (int f = 0; f < 30; ++f)
    EXPECT_TRUE(t.update(std::vector<Detection>{}, kT0 + ns(f * 0.04)).empty());
  EXPECT_EQ(t.live_tracks(), 0u);

  std::mt19937 rng(1);
  Walker w;
  double time = 1.2;
  for (int f = 0; f < 10; ++f, time += 0.04)
    t.update({noisy(walker_pose(w, time), 10, rng)}, kT0 + ns(time));
  ASSERT_EQ(t.update({noisy(walker_pose(w, time), 10, rng)}, kT0 + ns(time)).size(), 1u);
  int coasting = 0;
  for (int f = 0; f < 100; ++f) {
    time += 0.04;
    const auto& out = t.update(std::vector<Detection>{}, kT0 + ns(time));
    for (const auto& p : out) {
      EXPECT_EQ(p.state, TrackState::kCoasting);
      coasting++;
    }
  }
  EXPECT_EQ(coasting, 25);  // coast_s = 1 s at 25 Hz
  EXPECT_EQ(t.live_tracks(), 0u);
  EXPECT_EQ(t.stats().tracks_deleted, 1u);
}

// Catches tentative tracks being published by default, ids starting at 0, and the confirmation
// rule being off by one (confirm_hits = 3: published on the third frame set).
TEST(Tracker, ConfirmationAndFirstId) {
  std::mt19937 rng(2);
  Walker w;
  TrackerOptions with_tentative;
  with_tentative.include_tentative = true;
  Tracker t = make(), tt = make(with_tentative);
  for (int f = 0; f < 5; ++f) {
    const Detection d = noisy(walker_pose(w, f * 0.04), 10, rng);
    const auto& out = t.update({d}, kT0 + ns(f * 0.04));
    const auto& out_t = tt.update({d}, kT0 + ns(f * 0.04));
    ASSERT_EQ(out_t.size(), 1u);
    EXPECT_EQ(out_t[0].id, 1u);
    EXPECT_EQ(out_t[0].age_frames, static_cast<std::uint32_t>(f + 1));
    EXPECT_NEAR(out_t[0].age_s, f * 0.04, 1e-6);
    if (f < 2) {
      EXPECT_TRUE(out.empty()) << f;
      EXPECT_EQ(out_t[0].state, TrackState::kTentative);
    } else {
      ASSERT_EQ(out.size(), 1u) << f;
      EXPECT_EQ(out[0].id, 1u);
      EXPECT_EQ(out[0].state, TrackState::kConfirmed);
      EXPECT_EQ(out[0].detection, 0);
      EXPECT_FLOAT_EQ(out[0].score, 0.9f);
    }
  }
}

// A single false detection must never become a published track: catches tentative tracks that
// are confirmed without enough hits or never deleted.
TEST(Tracker, IsolatedFalseDetectionsAreNotPublished) {
  std::mt19937 rng(3);
  Tracker t = make();
  Walker real;
  for (int f = 0; f < 100; ++f) {
    std::vector<Detection> d{noisy(walker_pose(real, f * 0.04), 10, rng)};
    if (f % 7 == 3) {  // a ghost somewhere else, every few frames, never twice in a row
      Walker ghost{3000.0 + 500 * (f % 3), -2000, 0, 0};
      d.push_back(noisy(walker_pose(ghost, 0), 10, rng, 0.5f));
    }
    const auto& out = t.update(d, kT0 + ns(f * 0.04));
    for (const auto& p : out) EXPECT_EQ(p.id, 1u) << f;
  }
  EXPECT_LE(t.live_tracks(), 2u);
}

// Both input forms are one code path: catches the flat batch reading joints with a wrong stride.
TEST(Tracker, BatchInputEqualsPerPersonInput) {
  std::mt19937 rng(4);
  Tracker a = make(), b = make();
  Walker w1, w2{0, 1500, -1200, 0};
  for (int f = 0; f < 30; ++f) {
    std::vector<Detection> d{noisy(walker_pose(w1, f * 0.04), 15, rng),
                             noisy(walker_pose(w2, f * 0.04), 15, rng, 0.7f, 0.6f)};
    std::vector<float> scores, conf;
    std::vector<Joint3> joints;
    for (const auto& x : d) {
      scores.push_back(x.score);
      joints.insert(joints.end(), x.joints_mm.begin(), x.joints_mm.end());
      conf.insert(conf.end(), x.joint_confidence.begin(), x.joint_confidence.end());
    }
    const auto out_a = a.update(d, kT0 + ns(f * 0.04));
    const auto& out_b = b.update(
        DetectionBatch{d.size(), scores.data(), joints.data(), conf.data()}, kT0 + ns(f * 0.04));
    ASSERT_EQ(out_a.size(), out_b.size());
    for (std::size_t i = 0; i < out_a.size(); ++i) {
      EXPECT_EQ(out_a[i].id, out_b[i].id);
      for (int j = 0; j < kJoints; ++j) {
        EXPECT_EQ(out_a[i].joints_mm[j].x, out_b[i].joints_mm[j].x);
        EXPECT_EQ(out_a[i].joint_confidence[j], out_b[i].joint_confidence[j]);
      }
    }
  }
}

// Catches a detection of the wrong size being read past its end, or NaN joints poisoning the
// filters: such input is ignored (counted) or the joint dropped, never a crash or a NaN output.
TEST(Tracker, MalformedDetectionsAreIgnored) {
  std::mt19937 rng(5);
  Tracker t = make();
  Walker w;
  for (int f = 0; f < 10; ++f) {
    Detection good = noisy(walker_pose(w, f * 0.04), 10, rng);
    good.joints_mm[5].x = std::nanf("");  // one joint unusable
    Detection short_one = good;
    short_one.joints_mm.resize(7);
    Detection nan_score = good;
    nan_score.score = std::nanf("");
    Detection bad_conf = good;
    bad_conf.joint_confidence.resize(3);
    const auto& out = t.update({short_one, good, nan_score, bad_conf}, kT0 + ns(f * 0.04));
    for (const auto& p : out) {
      EXPECT_EQ(p.detection, 1);
      for (const auto& j : p.joints_mm) EXPECT_TRUE(std::isfinite(j.x) && std::isfinite(j.y));
    }
  }
  EXPECT_EQ(t.stats().ignored_detections, 30u);
  EXPECT_EQ(t.live_tracks(), 1u);
}

// ---- identities -----------------------------------------------------------------------------

// Two people walk straight at each other and pass shoulder to shoulder (400 mm apart), and two
// more cross at right angles, at 25 Hz and at 5 Hz (the demo model's rate on two cores, where a
// person moves 280 mm between frame sets). Catches an association without prediction (the last
// seen pose instead of the predicted one) swapping ids.
TEST(Tracker, CrossingPathsKeepIds) {
  for (FilterType filter : {FilterType::kKalman, FilterType::kOneEuro}) {
    for (double rate : {25.0, 5.0}) {
      TrackerOptions o;
      o.filter = filter;
      Tracker t = make(o);
      std::mt19937 rng(6);
      const std::vector<Walker> people = {
          {-4000, 200, 1400, 0, 0.0},
          {4000, -200, -1400, 0, 1.0},  // head-on, passing
          {-300, -4000, 0, 1300, 2.0},
          {-4300, 600, 1400, 0, 0.5},  // right-angle crossing
      };
      std::map<int, std::uint32_t> id_of;  // person -> id once confirmed
      const int frames = static_cast<int>(6 * rate);
      for (int f = 0; f < frames; ++f) {
        const double time = f / rate;
        std::vector<Detection> d;
        for (const auto& w : people) d.push_back(noisy(walker_pose(w, time), 20, rng));
        const auto& out = t.update(d, kT0 + ns(time));
        if (f < 2) continue;
        ASSERT_EQ(out.size(), people.size()) << "frame " << f << " at " << rate << " Hz";
        for (std::size_t p = 0; p < people.size(); ++p) {
          const TrackedPerson* tp = nearest(out, walker_pose(people[p], time));
          ASSERT_NE(tp, nullptr) << "frame " << f << " person " << p << " at " << rate << " Hz";
          auto [it, fresh] = id_of.emplace(static_cast<int>(p), tp->id);
          EXPECT_EQ(it->second, tp->id)
              << "id switch: frame " << f << " person " << p << " at " << rate << " Hz";
        }
      }
      EXPECT_EQ(t.stats().tracks_created, people.size());
    }
  }
}

// Two people 510 mm apart stand still, then both step left (350 mm and 260 mm). Mean joint
// distances: A-d1 250, A-d2 350, B-d1 260, B-d2 860 (beyond the gate). The cheapest pair first
// (A-d1) would leave B nothing; the optimal assignment matches A-d2 and B-d1. Catches a greedy
// association (B would coast and d2 start a new track).
TEST(Tracker, AssignmentIsOptimalNotGreedy) {
  Tracker t = make();
  const auto shifted = [](double dx) {
    std::vector<Joint3> pose = walker_pose(Walker{0, 0, 0, 0}, 0);
    for (auto& j : pose) j.x += static_cast<float>(dx);
    return Detection{0.9f, pose, std::vector<float>(kJoints, 0.9f)};
  };
  for (int f = 0; f < 10; ++f) t.update({shifted(0), shifted(510)}, kT0 + ns(f * 0.2));
  const auto& out = t.update({shifted(250), shifted(-350)}, kT0 + ns(10 * 0.2));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].id, 1u);
  EXPECT_EQ(out[0].state, TrackState::kConfirmed);
  EXPECT_EQ(out[0].detection, 1);  // A took d2
  EXPECT_EQ(out[1].id, 2u);
  EXPECT_EQ(out[1].detection, 0);  // B took d1
  EXPECT_EQ(t.stats().tracks_created, 2u);
}

// A person leaves the volume. Back within coast_s: the same id (coasting meanwhile). Back after
// delete_s: a new id, never the old one. Catches coasting that forgets ids, and deletion that
// does not happen (a stale id would be handed to someone else).
TEST(Tracker, LeavingAndReentering) {
  std::mt19937 rng(7);
  Tracker t = make();
  Walker w{0, 0, 800, 0};
  double time = 0;
  auto frame = [&](bool seen) -> const std::vector<TrackedPerson>& {
    time += 0.04;
    std::vector<Detection> d;
    if (seen) d.push_back(noisy(walker_pose(w, time), 15, rng));
    return t.update(d, kT0 + ns(time));
  };
  for (int f = 0; f < 20; ++f) frame(true);
  ASSERT_EQ(frame(true).at(0).id, 1u);
  // Gone 0.6 s (< coast_s = 1 s): coasting, published with a predicted pose.
  for (int f = 0; f < 15; ++f) {
    const auto& out = frame(false);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].state, TrackState::kCoasting);
    EXPECT_EQ(out[0].detection, -1);
    // The torso follows the body's velocity; the limbs cannot know the gait (they keep their
    // last pose), so only the torso is held to a tight bound.
    const auto truth = walker_pose(w, time);
    double torso = 0;
    for (int j : {0, 1, 2, 3, 6, 9, 12}) torso += dist(out[0].joints_mm[j], truth[j]) / 7;
    EXPECT_LT(torso, 60) << f;
  }
  const auto& back = frame(true);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].id, 1u);
  EXPECT_EQ(back[0].state, TrackState::kConfirmed);
  // Gone 3 s (> delete_s = 2 s): hidden after 1 s, deleted after 2 s; comes back as id 2.
  for (int f = 0; f < 75; ++f) {
    const auto& out = frame(false);
    EXPECT_EQ(out.size(), f < 25 ? 1u : 0u) << f;
  }
  EXPECT_EQ(t.live_tracks(), 0u);
  for (int f = 0; f < 3; ++f) frame(true);
  const auto& again = frame(true);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].id, 2u);
}

namespace {

// A walker at 600 mm/s seen in 20 frame sets at 25 Hz, then unseen for 1.5 s, then seen where he
// walked on: whether an empty frame set `quiet_s` before his return published nothing, and the
// output of his return.
struct Return {
  bool quiet_was_empty = false;
  std::vector<TrackedPerson> back;
};
Return walk_away_and_back(Tracker& t, double quiet_s) {
  std::mt19937 rng(8);
  Walker w{0, 0, 600, 0};
  for (int f = 0; f < 20; ++f)
    t.update({noisy(walker_pose(w, f * 0.04), 15, rng)}, kT0 + ns(f * 0.04));
  const double back = 19 * 0.04 + 1.5;
  Return r;
  r.quiet_was_empty = t.update(std::vector<Detection>{}, kT0 + ns(back - quiet_s)).empty();
  r.back = t.update({noisy(walker_pose(w, back), 15, rng)}, kT0 + ns(back));
  return r;
}

}  // namespace

// A hidden (coasted out, not yet deleted) track takes its id back: between coast_s and delete_s
// the person is not published but not forgotten. Catches deletion at coast_s.
TEST(Tracker, HiddenTrackRecoversItsId) {
  Tracker t = make();
  const Return r = walk_away_and_back(t, 0.1);
  EXPECT_TRUE(r.quiet_was_empty);
  ASSERT_EQ(r.back.size(), 1u);
  EXPECT_EQ(r.back[0].id, 1u);
}

// A track hidden soon (coast_s 0.2 s) is still predicted on for extrapolate_s, so a walker missed
// for 1.5 s is found where he walked on (900 mm further, beyond the fixed 500 mm gate) and keeps
// his id; with extrapolation stopping at 0.2 s the same walker gets a new id. Catches the
// prediction horizon tied to coast_s again, or hidden tracks published.
TEST(Tracker, HiddenTrackIsPredictedForExtrapolateS) {
  for (const double horizon : {2.0, 0.2}) {
    TrackerOptions o;
    o.coast_s = 0.2;
    o.delete_s = 3.0;
    o.extrapolate_s = horizon;
    o.gate_growth_mm_per_s = 0;
    Tracker t = make(o);
    const Return r = walk_away_and_back(t, 1.0);
    EXPECT_TRUE(r.quiet_was_empty);
    if (horizon > 1.5) {
      ASSERT_EQ(r.back.size(), 1u);
      EXPECT_EQ(r.back[0].id, 1u);
      EXPECT_EQ(t.stats().tracks_created, 1u);
    } else {
      for (const auto& p : r.back) EXPECT_NE(p.id, 1u) << "found 780 mm beyond a 500 mm gate";
      EXPECT_EQ(t.stats().tracks_created, 2u);  // a new tentative track
    }
  }
}

// "A camera drops out for a second": three people; for 1 s one person is not detected at all and
// the others are measured with three times the noise and some joints missing. Catches tracks
// lost, duplicated or swapped through the dropout: the same three ids before and after.
TEST(Tracker, CameraDropoutForASecond) {
  for (FilterType filter : {FilterType::kKalman, FilterType::kOneEuro}) {
    TrackerOptions o;
    o.filter = filter;
    o.bones = panoptic15_bones();
    Tracker t = make(o);
    std::mt19937 rng(9);
    const std::vector<Walker> people = {
        {-2000, 0, 1200, 0, 0.0}, {0, -1500, 0, 1000, 1.0}, {1500, 1500, -900, -400, 2.0}};
    std::set<std::uint32_t> ids;
    std::vector<std::uint32_t> before(3), after(3);
    for (int f = 0; f < 125; ++f) {  // 5 s at 25 Hz; the dropout is 2.0 s .. 3.0 s
      const double time = f * 0.04;
      const bool dropout = time >= 2.0 && time < 3.0;
      std::vector<Detection> d;
      for (std::size_t p = 0; p < people.size(); ++p) {
        if (dropout && p == 1) continue;
        Detection det = noisy(walker_pose(people[p], time), dropout ? 45 : 15, rng);
        if (dropout) {
          for (int j = 0; j < kJoints; j += 4) det.joint_confidence[j] = 0.05f;  // unusable
        }
        d.push_back(det);
      }
      const auto& out = t.update(d, kT0 + ns(time));
      for (const auto& p : out) ids.insert(p.id);
      // Person 1 coasts through: last seen at 1.96 s, unseen for exactly coast_s at 2.96 s.
      if (f >= 3) {
        EXPECT_EQ(out.size(), 3u) << "frame " << f;
      }
      for (std::size_t p = 0; p < people.size(); ++p) {
        const TrackedPerson* tp = nearest(out, walker_pose(people[p], time));
        if (f == 40) before[p] = tp ? tp->id : 0;
        if (f == 124) after[p] = tp ? tp->id : 0;
      }
    }
    EXPECT_EQ(before, after);
    EXPECT_EQ(ids.size(), 3u);
  }
}

// ---- duplicates -----------------------------------------------------------------------------

// The network reports each person twice with exactly equal scores (the demo model does so with
// near-equal ones): exactly one track, the lower-index detection kept, and the same result on a
// rerun. Catches NMS that keeps both, depends on sort stability, or alternates between the two.
TEST(Tracker, DuplicatesWithEqualScoresGiveOneTrack) {
  std::mt19937 rng(10);
  Tracker t = make(), rerun = make();
  Walker w;
  for (int f = 0; f < 40; ++f) {
    const Detection a = noisy(walker_pose(w, f * 0.04), 10, rng, 0.6f);
    Detection b = noisy(walker_pose(w, f * 0.04), 10, rng, 0.6f);
    for (auto& j : b.joints_mm) j.x += 80;  // 80 mm apart: the same person
    const auto& out = t.update({a, b}, kT0 + ns(f * 0.04));
    const auto& out2 = rerun.update({a, b}, kT0 + ns(f * 0.04));
    if (f >= 2) {
      ASSERT_EQ(out.size(), 1u) << f;
      EXPECT_EQ(out[0].id, 1u);
      EXPECT_EQ(out[0].detection, 0);
      ASSERT_EQ(out2.size(), 1u);
      EXPECT_EQ(out2[0].joints_mm[3].x, out[0].joints_mm[3].x);
    }
  }
  EXPECT_EQ(t.stats().duplicates_suppressed, 40u);
  EXPECT_EQ(t.stats().tracks_created, 1u);
}

// Fusion averages a person's duplicates by joint confidence: catches fusion weighting by score
// or ignoring a duplicate's confident joints.
TEST(Tracker, FusionAveragesDuplicatesByConfidence) {
  TrackerOptions o;
  o.nms_fuse = true;
  o.include_tentative = true;
  Tracker t = make(o);
  const auto truth = walker_pose(Walker{}, 0);
  Detection a{0.8f, truth, std::vector<float>(kJoints, 0.9f)};
  Detection b{0.7f, truth, std::vector<float>(kJoints, 0.3f)};
  for (auto& j : a.joints_mm) j.y += 40;
  for (auto& j : b.joints_mm) j.y -= 40;
  const auto& out = t.update({b, a}, kT0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].detection, 1);  // the higher score
  // (0.9 * 40 - 0.3 * 40) / 1.2 = 20 mm towards a.
  EXPECT_NEAR(out[0].joints_mm[0].y - truth[0].y, 20.0, 1e-3);
}

// Two real people standing close (450 mm apart on average) are not duplicates: catches an NMS
// threshold applied to the wrong distance (e.g. the nearest joint pair).
TEST(Tracker, ClosePeopleAreNotSuppressed) {
  std::mt19937 rng(11);
  Tracker t = make();
  Walker a{0, 0, 0, 0}, b{0, 450, 0, 0};
  for (int f = 0; f < 10; ++f)
    t.update({noisy(walker_pose(a, f * 0.04), 10, rng), noisy(walker_pose(b, f * 0.04), 10, rng)},
             kT0 + ns(f * 0.04));
  EXPECT_EQ(t.update({noisy(walker_pose(a, 0.4), 10, rng), noisy(walker_pose(b, 0.4), 10, rng)},
                     kT0 + ns(0.4))
                .size(),
            2u);
  EXPECT_EQ(t.stats().duplicates_suppressed, 0u);
}

namespace {

// A walker's pose moved sideways (y) by dy mm.
std::vector<Joint3> shifted_y(std::vector<Joint3> pose, double dy) {
  for (auto& j : pose) j.y += static_cast<float>(dy);
  return pose;
}

}  // namespace

// Two people walk side by side: 1500 mm apart for 1 s, then 400 mm apart (closer than the
// 600 mm NMS, as the demo sets it) for 1.7 s, then apart again, at 10 Hz; A's detections score
// higher, so the NMS drops B's while they are close. With rescue_s B's track takes its suppressed
// detection back every frame set: two confirmed tracks throughout, the same two ids. Without it
// B's track coasts and is hidden after coast_s. Catches the rescue not running, taking the kept
// detection's track's own measurement, or letting B's track follow A.
TEST(Tracker, RescueKeepsClosePeopleTheNmsMerges) {
  const auto apart = [](double time) {
    if (time < 1.0) return 1500.0;
    if (time < 1.39) return 1500.0 - 2750.0 * (time - 1.0);  // 1225, 950, 675 mm
    if (time < 2.99) return 400.0;
    if (time < 3.39) return 400.0 + 2750.0 * (time - 3.0);  // 400, 675, 950, 1225 mm
    return 1500.0;
  };
  for (const double rescue : {0.2, 0.0}) {
    TrackerOptions o;
    o.nms_distance_mm = 600;
    o.rescue_s = rescue;
    o.confirm_hits = 2;
    Tracker t = make(o);
    std::mt19937 rng(21);
    const Walker a{0, 0, 1400, 0};
    bool b_lost = false;
    for (int f = 0; f < 45; ++f) {
      const double time = f * 0.1;
      const auto pa = walker_pose(a, time), pb = shifted_y(pa, apart(time));
      const auto& out =
          t.update({noisy(pa, 20, rng, 0.9f), noisy(pb, 20, rng, 0.8f)}, kT0 + ns(time));
      if (f < 1) continue;
      const TrackedPerson* ta = nearest(out, pa, 200);
      const TrackedPerson* tb = nearest(out, pb, 200);
      ASSERT_NE(ta, nullptr) << "frame " << f;
      EXPECT_EQ(ta->id, 1u) << "frame " << f;
      if (rescue > 0) {
        ASSERT_NE(tb, nullptr) << "frame " << f;
        EXPECT_EQ(tb->id, 2u) << "frame " << f;
        EXPECT_EQ(tb->state, TrackState::kConfirmed) << "frame " << f;
      } else {
        b_lost = b_lost || tb == nullptr || tb->state != TrackState::kConfirmed;
      }
    }
    if (rescue > 0) {
      EXPECT_EQ(t.stats().duplicates_rescued, 17u);  // t = 1.4 .. 3.0 s, 400 mm apart
      EXPECT_EQ(t.stats().tracks_created, 2u);
    } else {
      EXPECT_TRUE(b_lost) << "without rescue the NMS should hide B";
      EXPECT_EQ(t.stats().duplicates_rescued, 0u);
    }
  }
}

// A person's duplicate lying between him and a second track (whose person has just left) stays
// suppressed: it is within that track's gate, but nearer the track of its own person. Catches a
// rescue that checks only the gate (the second track would be revived on the first person).
TEST(Tracker, RescueLeavesADuplicateSuppressed) {
  TrackerOptions o;
  o.nms_distance_mm = 600;
  o.rescue_s = 0.5;
  o.gate_mm = 800;
  o.confirm_hits = 2;
  Tracker t = make(o);
  std::mt19937 rng(22);
  const Walker a{0, 0, 1400, 0};
  for (int f = 0; f < 10; ++f) {
    const double time = f * 0.1;
    const auto pa = walker_pose(a, time);
    t.update({noisy(pa, 20, rng, 0.9f), noisy(shifted_y(pa, 900), 20, rng, 0.8f)}, kT0 + ns(time));
  }
  // B is gone; A arrives with a duplicate 350 mm towards where B was (550 mm from B's track).
  for (int f = 10; f < 15; ++f) {
    const double time = f * 0.1;
    const auto pa = walker_pose(a, time);
    const auto& out = t.update({noisy(pa, 20, rng, 0.9f), noisy(shifted_y(pa, 350), 20, rng, 0.8f)},
                               kT0 + ns(time));
    for (const auto& p : out) {
      if (p.id != 2u) continue;
      EXPECT_EQ(p.state, TrackState::kCoasting) << "frame " << f;
    }
  }
  EXPECT_EQ(t.stats().duplicates_rescued, 0u);
  EXPECT_EQ(t.stats().duplicates_suppressed, 5u);
}

// coast_age_ratio 0.5 with coast_s 1 s, at 25 Hz: a track seen for 0.44 s coasts 0.22 s (5 frame
// sets) when its person vanishes; one seen for 4 s coasts the full 1 s (25); with the ratio 0
// the young track coasts 1 s too. Catches the limit ignored, measured from the wrong stamps
// (age at the miss instead of time seen), or applied to long-lived tracks.
TEST(Tracker, CoastAgeRatioHidesYoungTracks) {
  const auto coasting_frames = [](double ratio, double seen_s) {
    TrackerOptions o;
    o.coast_age_ratio = ratio;
    Tracker t = make(o);
    std::mt19937 rng(23);
    const Walker w;
    const int seen = static_cast<int>(std::lround(seen_s * 25)) + 1;
    for (int f = 0; f < seen; ++f)
      t.update({noisy(walker_pose(w, f * 0.04), 10, rng)}, kT0 + ns(f * 0.04));
    int coasting = 0;
    for (int f = seen; f < seen + 60; ++f) {
      const auto& out = t.update(std::vector<Detection>{}, kT0 + ns(f * 0.04));
      for (const auto& p : out) {
        EXPECT_EQ(p.state, TrackState::kCoasting);
        coasting++;
      }
    }
    return coasting;
  };
  EXPECT_EQ(coasting_frames(0.5, 0.44), 5);
  EXPECT_EQ(coasting_frames(0.5, 4.0), 25);
  EXPECT_EQ(coasting_frames(0.0, 0.44), 25);
}

// ---- time -----------------------------------------------------------------------------------

// Frame sets at 25 Hz, then a 0.7 s gap, 10 Hz, 50 Hz, jittered stamps and a repeated stamp:
// catches filters that assume a fixed rate (they would lag or overshoot after a rate change) and
// a zero or negative dt producing NaN or an explosion.
TEST(Tracker, GapsAndRateChanges) {
  for (FilterType filter : {FilterType::kKalman, FilterType::kOneEuro}) {
    TrackerOptions o;
    o.filter = filter;
    Tracker t = make(o);
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> jitter(-0.004, 0.004);
    Walker w{0, 0, 1300, 300};
    std::vector<double> stamps;
    double time = 0;
    for (int f = 0; f < 50; ++f) stamps.push_back(time += 0.04);
    time += 0.7;
    for (int f = 0; f < 30; ++f) stamps.push_back(time += 0.1);
    for (int f = 0; f < 60; ++f) stamps.push_back(time += 0.02 + jitter(rng));
    stamps.insert(stamps.begin() + 100, stamps[99]);  // a repeated stamp
    double worst_late = 0;
    for (std::size_t i = 0; i < stamps.size(); ++i) {
      const auto truth = walker_pose(w, stamps[i]);
      const auto& out = t.update({noisy(truth, 15, rng)}, kT0 + ns(stamps[i]));
      if (i < 3) continue;
      ASSERT_EQ(out.size(), 1u) << i;
      EXPECT_EQ(out[0].id, 1u) << i;
      const double err = mean_joint_distance(out[0].joints_mm, truth);
      ASSERT_TRUE(std::isfinite(err));
      EXPECT_LT(err, 250) << "frame " << i;  // bounded even right after the gap
      if (i > 55) worst_late = std::max(worst_late, err);
    }
    EXPECT_LT(worst_late, 80) << "filter " << static_cast<int>(filter);
    EXPECT_EQ(t.stats().non_monotonic_stamps, 1u);
  }
}

// ---- ids and determinism --------------------------------------------------------------------

// People come and go one after another: every track gets a fresh id, in order of appearance,
// and reset() starts again at 1. Catches id reuse after deletion (a consumer would merge two
// people) and a counter not reset.
TEST(Tracker, IdsAreNeverReused) {
  std::mt19937 rng(13);
  TrackerOptions o;
  o.coast_s = 0.2;
  o.delete_s = 0.3;
  Tracker t = make(o);
  std::vector<std::uint32_t> seen;
  double time = 0;
  for (int person = 0; person < 12; ++person) {
    Walker w{-1000.0 + 300 * (person % 4), 0, 1000, 0};
    for (int f = 0; f < 8; ++f) {
      time += 0.04;
      for (const auto& p : t.update({noisy(walker_pose(w, f * 0.04), 10, rng)}, kT0 + ns(time)))
        if (seen.empty() || seen.back() != p.id) seen.push_back(p.id);
    }
    for (int f = 0; f < 10; ++f) t.update(std::vector<Detection>{}, kT0 + ns(time += 0.04));
  }
  ASSERT_EQ(seen.size(), 12u);
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], i + 1);
  t.reset();
  EXPECT_EQ(t.live_tracks(), 0u);
  std::uint32_t first = 0;
  for (int f = 0; f < 4; ++f)
    for (const auto& p :
         t.update({noisy(walker_pose(Walker{}, f * 0.04), 10, rng)}, kT0 + ns(f * 0.04)))
      first = p.id;
  EXPECT_EQ(first, 1u);
}

// Same input, same output, bit for bit, for a new tracker and after reset(): catches iteration
// over unordered containers, uninitialised state in recycled track slots, or state surviving
// reset().
TEST(Tracker, Deterministic) {
  std::vector<std::vector<Detection>> frames;
  std::mt19937 rng(14);
  const std::vector<Walker> people = {
      {-2000, 0, 1200, 0}, {2000, 300, -1200, 0}, {0, -2500, 0, 900}};
  for (int f = 0; f < 120; ++f) {
    std::vector<Detection> d;
    for (std::size_t p = 0; p < people.size(); ++p)
      if ((f / 20 + p) % 4 != 0) d.push_back(noisy(walker_pose(people[p], f * 0.04), 20, rng));
    frames.push_back(d);
  }
  TrackerOptions o;
  o.bones = panoptic15_bones();
  auto run = [&](Tracker& t) {
    std::vector<TrackedPerson> all;
    for (std::size_t f = 0; f < frames.size(); ++f)
      for (const auto& p : t.update(frames[f], kT0 + ns(f * 0.04))) all.push_back(p);
    return all;
  };
  Tracker a = make(o), b = make(o);
  const auto ra = run(a), rb = run(b);
  a.reset();
  const auto rc = run(a);
  ASSERT_EQ(ra.size(), rb.size());
  ASSERT_EQ(ra.size(), rc.size());
  ASSERT_GT(ra.size(), 200u);
  for (std::size_t i = 0; i < ra.size(); ++i)
    for (const auto* other : {&rb[i], &rc[i]}) {
      EXPECT_EQ(ra[i].id, other->id);
      EXPECT_EQ(ra[i].state, other->state);
      for (int j = 0; j < kJoints; ++j) {
        EXPECT_EQ(ra[i].joints_mm[j].x, other->joints_mm[j].x);
        EXPECT_EQ(ra[i].joints_mm[j].z, other->joints_mm[j].z);
        EXPECT_EQ(ra[i].joint_confidence[j], other->joint_confidence[j]);
      }
    }
}

// ---- smoothing ------------------------------------------------------------------------------

// Walking with 15 mm of measurement noise at 25 Hz: the tracked joints' mean acceleration error
// (jitter) against the noiseless truth is well below the raw detections'. The Kalman filter also
// lowers the mean position error; the One Euro filter trades some of it for less jitter (its lag
// on swinging limbs; docs/tracking.md), less reduction but still a clear one. Catches a filter
// that passes measurements through, or one whose lag outweighs its smoothing.
TEST(Tracker, SmoothingReducesJitter) {
  for (FilterType filter : {FilterType::kKalman, FilterType::kOneEuro}) {
    TrackerOptions o;
    o.filter = filter;
    o.bones = panoptic15_bones();
    Tracker t = make(o);
    std::mt19937 rng(15);
    Walker w{-3000, 0, 1400, 0};
    std::vector<std::vector<Joint3>> truth, raw, tracked;
    double raw_err = 0, tracked_err = 0;
    for (int f = 0; f < 150; ++f) {
      const auto pose = walker_pose(w, f * 0.04);
      const Detection d = noisy(pose, 15, rng);
      const auto& out = t.update({d}, kT0 + ns(f * 0.04));
      if (f < 10) continue;  // filters settle
      ASSERT_EQ(out.size(), 1u);
      truth.push_back(pose);
      raw.push_back(d.joints_mm);
      tracked.push_back(out[0].joints_mm);
      raw_err += mean_joint_distance(d.joints_mm, pose);
      tracked_err += mean_joint_distance(out[0].joints_mm, pose);
    }
    const double raw_jitter = accel_error(raw, truth, 0.04);
    const double tracked_jitter = accel_error(tracked, truth, 0.04);
    // The figures docs/tracking.md quotes.
    std::printf(
        "%s: jitter %.0f vs raw %.0f mm/s^2 (%.2f x), mean joint error %.1f vs raw %.1f mm\n",
        filter == FilterType::kKalman ? "kalman" : "one_euro", tracked_jitter, raw_jitter,
        tracked_jitter / raw_jitter, tracked_err / truth.size(), raw_err / truth.size());
    if (filter == FilterType::kKalman) {
      EXPECT_LT(tracked_jitter, 0.5 * raw_jitter) << tracked_jitter << " vs " << raw_jitter;
      EXPECT_LT(tracked_err, raw_err);
    } else {
      EXPECT_LT(tracked_jitter, 0.75 * raw_jitter) << tracked_jitter << " vs " << raw_jitter;
      EXPECT_LT(tracked_err, 1.25 * raw_err);
    }
  }
}

// Noiseless walking at 1.4 m/s, limbs swinging: the tracked pose's mean joint error (all lag) is
// at most one frame of walking (1400 mm/s x 40 ms = 56 mm) with the default Kalman and One Euro
// parameters. Catches over-smoothing defaults.
TEST(Tracker, LagBoundedAtWalkingSpeed) {
  for (FilterType filter : {FilterType::kKalman, FilterType::kOneEuro}) {
    TrackerOptions o;
    o.filter = filter;
    Tracker t = make(o);
    Walker w{-3000, 0, 1400, 0};
    double err = 0, along = 0;
    int n = 0;
    for (int f = 0; f < 150; ++f) {
      const auto pose = walker_pose(w, f * 0.04);
      Detection d{0.9f, pose, std::vector<float>(kJoints, 0.9f)};
      const auto& out = t.update({d}, kT0 + ns(f * 0.04));
      if (f < 25) continue;
      ASSERT_EQ(out.size(), 1u);
      err += mean_joint_distance(out[0].joints_mm, pose);
      for (int j = 0; j < kJoints; ++j) along += pose[j].x - out[0].joints_mm[j].x;
      n++;
    }
    std::printf("%s: noiseless mean joint error %.1f mm, mean lag along the walk %.1f mm\n",
                filter == FilterType::kKalman ? "kalman" : "one_euro", err / n,
                along / (n * kJoints));
    EXPECT_LE(err / n, 56.0) << "filter " << static_cast<int>(filter);
    EXPECT_LE(along / (n * kJoints), 56.0) << "filter " << static_cast<int>(filter);
  }
}

// A walker on a circle (radius 1.5 m at 1.4 m/s, 15 mm of noise) tracked with demo.yaml's
// Kalman filter, with and without kalman.output_process_noise_mm_s2. Catches an output filter
// that is not what gets published (the error does not fall).
TEST(Tracker, OutputFilterFollowsATurn) {
  const double radius = 1500, speed = 1400, dt = 0.04;
  const auto error = [&](double output_noise) {
    TrackerOptions o;
    o.kalman = {8000, 100, 800, output_noise};  // demo.yaml's: a filter that smooths hard
    Tracker t = make(o);
    std::mt19937 rng(31);
    double sum = 0;
    int n = 0;
    for (int f = 0; f < 200; ++f) {
      const double a = speed / radius * f * dt;
      const Walker w{radius * std::cos(a), radius * std::sin(a), -speed * std::sin(a),
                     speed * std::cos(a), 2 * kPi * 0.9 * f * dt};
      const auto truth = walker_pose(w, 0);
      const auto& out = t.update({noisy(truth, 15, rng)}, kT0 + ns(f * dt));
      if (f < 10) continue;  // filters settle
      EXPECT_EQ(out.size(), 1u) << f;
      if (out.empty()) return 1e9;
      sum += mean_joint_distance(out[0].joints_mm, truth);
      n++;
    }
    return sum / n;
  };
  const double plain = error(0), quick = error(16000);
  std::printf("turn: mean joint error %.1f mm (association filter) vs %.1f mm (output filter)\n",
              plain, quick);
  EXPECT_LT(quick, 0.8 * plain);
}

// Four walkers, two of them passing 150 mm apart, with 150 mm of noise and a fifth of the
// detections missing, so that which detection each track takes depends on its predicted pose:
// every frame set's (id, detection) pairs are the same with and without an output filter, while
// a quicker association filter changes them. Catches an output filter that feeds back into
// association (measuring distances from the published pose fails it).
TEST(Tracker, OutputFilterLeavesAssociationAlone) {
  const auto matches = [](KalmanOptions k) {
    TrackerOptions o;
    o.kalman = k;
    o.nms_distance_mm = 0;  // both detections reach association however close
    Tracker t = make(o);
    std::mt19937 rng(32);
    std::uniform_real_distribution<double> u(0, 1);
    const Walker walkers[] = {{-3000, -1050, 1400, 350},
                              {-3000, 1050, 1400, -350},
                              {-3000, 3000, 1400, -350},
                              {3000, -1500, -1400, 600}};
    std::vector<std::vector<std::pair<std::uint32_t, int>>> out;
    for (int f = 0; f < 150; ++f) {
      std::vector<Detection> dets;
      for (const Walker& w : walkers)
        if (u(rng) > 0.2) dets.push_back(noisy(walker_pose(w, f * 0.04), 150, rng));
      std::vector<std::pair<std::uint32_t, int>> frame;
      for (const auto& p : t.update(dets, kT0 + ns(f * 0.04))) frame.push_back({p.id, p.detection});
      out.push_back(frame);
    }
    return out;
  };
  const auto plain = matches({8000, 100, 800, 0});
  EXPECT_EQ(matches({8000, 100, 800, 16000}), plain);
  EXPECT_NE(matches({16000, 100, 800, 0}), plain);
}

// Bone lengths converge to the skeleton's, and a joint that suddenly breaks its bone (a wrist
// mislocated 250 mm for one frame set) is followed much less than without the bone check.
// Catches bone estimates never updated, the wrong endpoint blamed, or no down-weighting.
TEST(Tracker, BoneLengthConsistency) {
  for (FilterType filter : {FilterType::kKalman, FilterType::kOneEuro}) {
    TrackerOptions with_bones;
    with_bones.filter = filter;
    with_bones.bones = panoptic15_bones();
    TrackerOptions without = with_bones;
    without.bones.clear();
    Tracker a = make(with_bones), b = make(without);
    std::mt19937 rng(16);
    Walker w{0, 0, 300, 0};
    Joint3 wrist_a{}, wrist_b{};
    std::vector<Joint3> truth;
    for (int f = 0; f < 60; ++f) {
      truth = walker_pose(w, f * 0.04);
      Detection d = noisy(truth, 8, rng);
      if (f == 59) d.joints_mm[5].z -= 250;  // left wrist far below the elbow: bone 4-5 broken
      const auto& oa = a.update({d}, kT0 + ns(f * 0.04));
      const auto& ob = b.update({d}, kT0 + ns(f * 0.04));
      if (f < 2) continue;  // tentative
      ASSERT_EQ(oa.size(), 1u);
      ASSERT_EQ(ob.size(), 1u);
      wrist_a = oa[0].joints_mm[5];
      wrist_b = ob[0].joints_mm[5];
      if (f == 58) {
        const auto* lengths = a.bone_lengths(oa[0].id);
        ASSERT_NE(lengths, nullptr);
        const auto expected = walker_bone_lengths();
        for (std::size_t i = 0; i < expected.size(); ++i)
          EXPECT_NEAR((*lengths)[i], expected[i], 8.0) << "bone " << i;
        EXPECT_EQ(b.bone_lengths(ob[0].id)->size(), 0u);
      }
    }
    const double pulled_a = dist(wrist_a, truth[5]), pulled_b = dist(wrist_b, truth[5]);
    EXPECT_LT(pulled_a, 0.5 * pulled_b)
        << "filter " << static_cast<int>(filter) << ": " << pulled_a << " vs " << pulled_b;
    // The elbow, measured correctly, is not the one blamed.
    EXPECT_LT(dist(a.update(std::vector<Detection>{}, kT0 + ns(60 * 0.04))[0].joints_mm[4],
                   walker_pose(w, 60 * 0.04)[4]),
              40.0);
  }
}

// ---- confidence -----------------------------------------------------------------------------

// The published joint confidence follows the network's score (0.3 vs 0.9), drops where the
// measurements disagree with the track (one joint jumping around), and falls while coasting.
// Catches a confidence copied from the detection, or constant.
TEST(Tracker, JointConfidenceCombinesNetworkAndAgreement) {
  std::mt19937 rng(17);
  std::normal_distribution<double> jump(0, 150);
  Tracker t = make();
  Walker w{0, 0, 500, 0};
  std::vector<TrackedPerson> last;
  for (int f = 0; f < 50; ++f) {
    Detection d = noisy(walker_pose(w, f * 0.04), 8, rng);
    d.joint_confidence[1] = 0.3f;                        // nose: the network is unsure
    d.joints_mm[14].x += static_cast<float>(jump(rng));  // right ankle: inconsistent
    last = t.update({d}, kT0 + ns(f * 0.04));
  }
  ASSERT_EQ(last.size(), 1u);
  const auto& c = last[0].joint_confidence;
  EXPECT_NEAR(c[0], 0.9f, 0.05f);  // steady, confident
  EXPECT_NEAR(c[1], 0.3f, 0.05f);  // the network's doubt
  EXPECT_LT(c[14], 0.75f * c[0]);  // the track's doubt
  for (float v : c) EXPECT_TRUE(v >= 0 && v <= 1);
  // Coasting half of coast_s: about half the confidence.
  std::vector<TrackedPerson> coasting;
  for (int f = 50; f < 62; ++f) coasting = t.update(std::vector<Detection>{}, kT0 + ns(f * 0.04));
  ASSERT_EQ(coasting.size(), 1u);
  EXPECT_NEAR(coasting[0].joint_confidence[0], c[0] * (1 - 12 * 0.04), 0.03);
}

// ---- appearance -----------------------------------------------------------------------------

namespace {

// A colour descriptor (3 values per bone of panoptic15_bones()) of one colour with noise, as
// mvpd::appearance gives for a person in one-coloured clothes.
std::vector<float> dressed(float b, float g, float r, std::mt19937& rng, double sigma = 0.03) {
  std::normal_distribution<double> n(0, sigma);
  std::vector<float> out;
  for (int bone = 0; bone < 14; ++bone)
    for (float c : {b, g, r}) out.push_back(std::clamp(static_cast<float>(c + n(rng)), 0.0f, 1.0f));
  return out;
}

TrackerOptions with_appearance(bool on) {
  TrackerOptions o;
  o.bones = panoptic15_bones();
  o.gate_growth_mm_per_s = 2500;  // a track unseen for a while may be found far from its guess
  o.appearance.enabled = on;
  return o;
}

// Two people walk at each other 300 mm apart, are missed together for 0.6 s as they meet (one
// hides the other from most cameras), and have turned back when they are seen again: each is
// now where the other's prediction points. Returns person -> id before and after the miss.
std::pair<std::vector<std::uint32_t>, std::vector<std::uint32_t>> meet_and_turn_back(
    Tracker& t, bool describe) {
  std::mt19937 rng(21);
  const Walker a{-2000, 150, 1400, 0, 0.0}, b{2000, -150, -1400, 0, 1.0};
  std::vector<std::uint32_t> before(2), after(2);
  for (int f = 0; f <= 30; ++f) {  // 10 Hz; they meet at 1.43 s
    const double time = f * 0.1;
    if (time > 1.15 && time < 1.85) {
      t.update(std::vector<Detection>{}, kT0 + ns(time));
      continue;
    }
    // After the miss they walk back the way they came, from where they met.
    auto pose = [&](const Walker& w) {
      if (time < 1.43) return walker_pose(w, time);
      Walker back = w;
      back.x0 = w.x0 + w.vx * 1.43 - (-w.vx) * 1.43;
      back.vx = -w.vx;
      return walker_pose(back, time);
    };
    std::vector<Detection> d = {noisy(pose(a), 20, rng), noisy(pose(b), 20, rng)};
    if (describe) {
      d[0].appearance = dressed(0.1f, 0.1f, 0.9f, rng);  // red
      d[1].appearance = dressed(0.9f, 0.3f, 0.1f, rng);  // blue
    }
    const auto& out = t.update(d, kT0 + ns(time));
    for (int p = 0; p < 2; ++p) {
      const TrackedPerson* tp = nearest(out, p == 0 ? pose(a) : pose(b));
      if (f == 11) before[p] = tp ? tp->id : 0;
      if (f == 30) after[p] = tp ? tp->id : 0;
    }
  }
  return {before, after};
}

}  // namespace

// Where positions cannot tell people apart, clothes can: two people who meet unseen and turn
// back are each found where the other's prediction points. Pose alone swaps their ids (checked,
// so that the scene stays a hard one); with appearance.enabled the ids stay with their people.
// Catches the appearance cost or gate not reaching the association.
TEST(Tracker, AppearanceKeepsIdsWherePosesSwapThem) {
  {
    Tracker t = make(with_appearance(false));
    const auto [before, after] = meet_and_turn_back(t, true);
    ASSERT_NE(before[0], 0u);
    ASSERT_NE(before[1], 0u);
    EXPECT_EQ(after[0], before[1]) << "pose alone no longer swaps: the scene tests nothing";
    EXPECT_EQ(after[1], before[0]);
  }
  Tracker t = make(with_appearance(true));
  const auto [before, after] = meet_and_turn_back(t, true);
  ASSERT_NE(before[0], 0u);
  ASSERT_NE(before[1], 0u);
  EXPECT_NE(before[0], before[1]);
  EXPECT_EQ(after, before);
  EXPECT_GT(t.stats().appearance_refused, 0u);
  EXPECT_EQ(t.stats().tracks_created, 2u);
}

// Catches the cue acting when it has nothing to say: descriptors that are all NaN (no camera saw
// the person), too few bones seen, a descriptor of the wrong length (ignored and counted), or
// appearance.enabled false must give exactly the pose-only result.
TEST(Tracker, SilentOrMissingAppearanceIsPoseOnly) {
  auto run = [](const TrackerOptions& o, int variant) {
    Tracker t = make(o);
    std::mt19937 rng(22), look(23);
    const std::vector<Walker> people = {{-4000, 200, 1400, 0, 0.0}, {4000, -200, -1400, 0, 1.0}};
    std::vector<std::vector<std::uint32_t>> ids;
    for (int f = 0; f < 60; ++f) {
      std::vector<Detection> d;
      for (const auto& w : people) {
        d.push_back(noisy(walker_pose(w, f * 0.1), 20, rng));
        std::vector<float> a = dressed(0.5f, 0.5f, 0.5f, look);
        if (variant == 1) std::fill(a.begin(), a.end(), NAN);
        if (variant == 2) std::fill(a.begin() + 9, a.end(), NAN);  // 3 bones < min_bones
        if (variant == 3) a.resize(a.size() - 3);
        if (variant != 4) d.back().appearance = a;
      }
      std::vector<std::uint32_t> frame;
      for (const auto& p : t.update(d, kT0 + ns(f * 0.1))) frame.push_back(p.id);
      ids.push_back(frame);
    }
    return std::make_pair(ids, t.stats().appearance_ignored);
  };
  const auto pose_only = run(with_appearance(true), 4);
  for (int variant : {1, 2, 3}) {
    const auto r = run(with_appearance(true), variant);
    EXPECT_EQ(r.first, pose_only.first) << "variant " << variant;
    EXPECT_EQ(r.second, variant == 3 ? 120u : 0u) << "variant " << variant;
  }
  EXPECT_EQ(run(with_appearance(false), 0).first, pose_only.first);
}

// A detection dressed differently from the only track near it is another person: it is not
// matched to that track, and (two people standing together before either has a track of its own
// is left to the NMS) the track does not take it when its own person is missed. Catches the gate
// applied to the cost only (a cheap pose match would still win).
TEST(Tracker, AppearanceGateRefusesAnotherPersonsDetection) {
  Tracker t = make(with_appearance(true));
  std::mt19937 rng(24);
  const Walker a{0, 0, 600, 0};
  for (int f = 0; f < 10; ++f) {
    Detection d = noisy(walker_pose(a, f * 0.1), 15, rng);
    d.appearance = dressed(0.1f, 0.8f, 0.1f, rng);  // green
    t.update({d}, kT0 + ns(f * 0.1));
  }
  // Now only a person in red, 150 mm from the green track's prediction.
  Walker b = a;
  b.y0 = 150;
  Detection d = noisy(walker_pose(b, 1.0), 15, rng);
  d.appearance = dressed(0.1f, 0.1f, 0.9f, rng);
  const auto& out = t.update({d}, kT0 + ns(1.0));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 1u);
  EXPECT_EQ(out[0].state, TrackState::kCoasting) << "the green track took the red detection";
  EXPECT_EQ(t.stats().appearance_refused, 1u);
}
