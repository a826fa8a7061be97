// Shelf/Campus PCP against hand-computed cases on the integer skeleton of builders.hpp (limb
// lengths: legs 420/400, forearms 250, upper arms ~269, head 200, torso 600 mm). A part (s, e)
// is correct iff (|p_s - g_s| + |p_e - g_e|) / 2 <= 0.5 |g_s - g_e|.
#include <gtest/gtest.h>

#include "builders.hpp"
#include "mvpd/evaluation/numpy_sum.hpp"
#include "mvpd/evaluation/pcp.hpp"

namespace ev = mvpd::evaluation;
using namespace mvpd_eval_test;

namespace {

constexpr double e8 = 1e-8;

ev::PcpMetrics evaluate(const std::vector<Frame>& frames, ev::PcpOptions options = {}) {
  auto m = ev::evaluate_pcp(frames, options);
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  return m.ok() ? m.value() : ev::PcpMetrics{};
}

Frame frame(std::vector<GtPerson> gts, std::vector<PredRow> preds) {
  Frame f;
  f.gt = std::move(gts);
  f.pred = std::move(preds);
  return f;
}

// Four actors 1.5 m apart in frame order 0..3.
std::vector<Point3> actor(int a) {
  return shelf_person(1500.0 * a);
}

std::size_t group_index(const char* name) {
  const auto& groups = ev::pcp_bone_groups();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (std::string(groups[g].name) == name) return g;
  }
  ADD_FAILURE() << name;
  return 0;
}

}  // namespace

// Catches wrong epsilons or part counts: perfect predictions of 4 actors in 2 frames give
// 20/(20+1e-8) per actor, 2*len/(2*len+1e-8) per bone group, and recall 8/(8+1e-8).
TEST(Pcp, PerfectPredictions) {
  std::vector<GtPerson> gts;
  std::vector<PredRow> preds;
  for (int a = 0; a < 4; ++a) {
    gts.push_back(gt(actor(a), a));
    preds.push_back(pred(actor(a), 0.9));
  }
  const auto m = evaluate({frame(gts, preds), frame(gts, preds)});
  ASSERT_EQ(m.actor_pcp.size(), 4u);
  for (double v : m.actor_pcp) EXPECT_EQ(v, 20.0 / (20.0 + e8));
  EXPECT_EQ(m.avg_pcp, ((m.actor_pcp[0] + m.actor_pcp[1]) + m.actor_pcp[2]) / 3.0);
  for (std::size_t g = 0; g < ev::pcp_bone_groups().size(); ++g) {
    const double n = 2.0 * ev::pcp_bone_groups()[g].bones.size();
    for (double v : m.bone_person_pcp[g]) EXPECT_EQ(v, n / (n + e8));
  }
  EXPECT_EQ(m.recall_500mm, 8.0 / (8.0 + e8));
  EXPECT_EQ(m.total_gt, 8u);
}

// Catches a strict comparison: moving Top-Head by exactly the head length (200 mm) leaves the
// head correct ((0 + 200) / 2 <= 100); 201 mm makes it wrong.
TEST(Pcp, PartBoundaryIsInclusive) {
  auto p = actor(0);
  p[13][2] += 200.0;
  auto m = evaluate({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  EXPECT_EQ(m.correct_parts[0], 10.0);
  p[13][2] += 1.0;
  m = evaluate({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  EXPECT_EQ(m.correct_parts[0], 9.0);
  EXPECT_EQ(m.bone_person_pcp[group_index("Head")][0], 0.0);
  EXPECT_EQ(m.actor_pcp[0], 9.0 / (10.0 + e8));
}

// Catches a torso built from single joints instead of hip centres: hips moved apart
// symmetrically keep the centre (torso right, both upper legs wrong); hips moved up 400 mm move
// the centre by 400 (400/2 <= 300: right), by 700 (350 > 300: wrong).
TEST(Pcp, TorsoUsesHipCentres) {
  auto p = actor(0);
  p[2][0] -= 2000.0;
  p[3][0] += 2000.0;
  auto m = evaluate({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  EXPECT_EQ(m.bone_correct[0][9], 1.0);
  EXPECT_EQ(m.bone_person_pcp[group_index("Upper legs")][0], 0.0);
  EXPECT_EQ(m.bone_person_pcp[group_index("Torso")][0], 1.0 / (1.0 + e8));

  p = actor(0);
  p[2][2] += 400.0;
  p[3][2] += 400.0;
  m = evaluate({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  EXPECT_EQ(m.bone_correct[0][9], 1.0);
  p[2][2] += 300.0;
  p[3][2] += 300.0;
  m = evaluate({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  EXPECT_EQ(m.bone_correct[0][9], 0.0);
}

// Catches a non-strict recall threshold and parts skipped for far matches: a pose 500 mm off
// (every joint moved (300, 400, 0)) is not matched; one 499 mm off is. A pose whose mean error is
// 600 mm but whose head is exact still scores the head part.
TEST(Pcp, RecallIsStrictAndFarMatchesStillScoreParts) {
  auto m = evaluate({frame({gt(actor(0), 0)}, {pred(shifted(actor(0), 300, 400, 0), 0.9)})});
  EXPECT_EQ(m.match_gt, 0u);
  EXPECT_EQ(m.recall_500mm, 0.0);
  m = evaluate({frame({gt(actor(0), 0)}, {pred(shifted(actor(0), 0, 0, 499), 0.9)})});
  EXPECT_EQ(m.match_gt, 1u);
  EXPECT_EQ(m.recall_500mm, 1.0 / (1.0 + e8));

  auto p = actor(0);
  for (int j = 0; j < 12; ++j) p[j][1] += 700.0;  // mean over 14 joints: 12 * 700 / 14 = 600
  m = evaluate({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  EXPECT_EQ(m.match_gt, 0u);
  EXPECT_EQ(m.correct_parts[0], 1.0);
  EXPECT_EQ(m.bone_correct[0][8], 1.0);
}

// Catches a one-to-one assignment: one prediction serves two actors 100 mm apart (every part of
// actor 1 is within half its length: 100 <= 0.5 * 200 for the head).
TEST(Pcp, OnePredictionMayServeSeveralActors) {
  const auto a0 = actor(0);
  const auto a1 = shifted(a0, 0, 100, 0);
  const auto m = evaluate({frame({gt(a0, 0), gt(a1, 1)}, {pred(a0, 0.9), pred(actor(3), 0.95)})});
  EXPECT_EQ(m.match_gt, 2u);
  EXPECT_EQ(m.correct_parts[0], 10.0);
  EXPECT_EQ(m.correct_parts[1], 10.0);
}

// Catches an average over all actors: avg_pcp is the mean of the first three actors only, even
// with a fourth (Shelf has four); actor 3 (all wrong) does not lower it.
TEST(Pcp, AverageIsOverFirstThreeActors) {
  auto p1 = actor(1);
  p1[13][2] += 300.0;  // head wrong: 9/10
  const auto m = evaluate({frame(
      {gt(actor(0), 0), gt(actor(1), 1), gt(actor(2), 2), gt(shifted(actor(3), 0, 5000, 0), 3)},
      {pred(actor(0), 0.9), pred(p1, 0.9), pred(actor(2), 0.9)})});
  EXPECT_EQ(m.actor_pcp[3], 0.0);
  EXPECT_EQ(m.actor_pcp[1], 9.0 / (10.0 + e8));
  const double first3[3] = {m.actor_pcp[0], m.actor_pcp[1], m.actor_pcp[2]};
  EXPECT_EQ(m.avg_pcp, ev::numpy_mean(first3, 3));
  EXPECT_NEAR(m.avg_pcp, 29.0 / 30.0, 1e-8);
  EXPECT_EQ(m.average_actors, 3u);
}

// Catches absent actors counted as misses: an actor absent in every frame gets PCP 0 and adds
// nothing to total_gt; null slots and missing trailing actors are the same.
TEST(Pcp, AbsentActorsAreNotCounted) {
  ev::PcpOptions options;
  options.num_actors = 4;
  const auto m = evaluate({frame({gt(actor(0), 0), absent(1), gt(actor(2), 2)},
                                 {pred(actor(0), 0.9), pred(actor(2), 0.8)})},
                          options);
  EXPECT_EQ(m.total_gt, 2u);
  EXPECT_EQ(m.actor_pcp[1], 0.0);
  EXPECT_EQ(m.actor_pcp[3], 0.0);
  EXPECT_EQ(m.total_parts[1], 0.0);
  EXPECT_EQ(m.bone_person_pcp[0][1], 0.0);
}

// Catches dropped rows used for matching: the exact row is dropped (valid -1), so the actor is
// matched to the far kept row and scores nothing.
TEST(Pcp, DroppedRowsAreIgnored) {
  const auto m = evaluate({frame(
      {gt(actor(0), 0)}, {pred(actor(0), 0.9, -1.0), pred(shifted(actor(0), 0, 3000, 0), 0.1)})});
  EXPECT_EQ(m.dropped_rows, 1u);
  EXPECT_EQ(m.correct_parts[0], 0.0);
  EXPECT_EQ(m.match_gt, 0u);
}

// Catches a crash where the official code raises (np.stack of no rows): such a frame counts its
// present actors as misses and is reported.
TEST(Pcp, FrameWithoutKeptRowsCountsAsMiss) {
  const auto m = evaluate({frame({gt(actor(0), 0)}, {pred(actor(0), 0.9, -1.0)}),
                           frame({gt(actor(0), 0)}, {pred(actor(0), 0.9)})});
  EXPECT_EQ(m.frames_without_predictions, 1u);
  EXPECT_EQ(m.total_gt, 2u);
  EXPECT_EQ(m.total_parts[0], 20.0);
  EXPECT_EQ(m.actor_pcp[0], 10.0 / (20.0 + e8));
}

// Catches PCP on a skeleton it was not defined for.
TEST(Pcp, WrongJointCountIsAnError) {
  auto p = actor(0);
  p.push_back({0, 0, 0});
  const auto r = ev::evaluate_pcp({frame({gt(actor(0), 0)}, {pred(p, 0.9)})});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("14 Shelf joints"), std::string::npos) << r.error().message;
}
