// Panoptic-style metrics against hand-computed cases. Distances are exact (3-4-5 offsets on
// integer skeletons), so each expected AP below is written out from the definition in
// docs/evaluation.md: recall r_k = #TP_k / (G + 1e-5), precision p_k = #TP_k / (k + 1e-5),
// then the right-to-left running max of p and the sum over recall steps.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "builders.hpp"
#include "mvpd/evaluation/panoptic.hpp"

namespace ev = mvpd::evaluation;
using namespace mvpd_eval_test;

namespace {

constexpr double e = 1e-5;

ev::PanopticMetrics evaluate(const std::vector<Frame>& frames, ev::PanopticOptions options = {}) {
  auto m = ev::evaluate_panoptic(frames, options);
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  return m.ok() ? m.value() : ev::PanopticMetrics{};
}

Frame frame(std::vector<GtPerson> gts, std::vector<PredRow> preds) {
  Frame f;
  f.gt = std::move(gts);
  f.pred = std::move(preds);
  return f;
}

}  // namespace

// Catches wrong epsilons or a wrong integration: perfect predictions give AP = (3/(3+e))^2 (three
// recall steps of 1/(3+e), each at the running-max precision 3/(3+e)), not 1.
TEST(Panoptic, PerfectPredictions) {
  const auto a = panoptic_person(0), b = panoptic_person(2000), c = panoptic_person(-2000);
  const auto m = evaluate(
      {frame({gt(a), gt(b)}, {pred(a, 0.9), pred(b, 0.8)}), frame({gt(c)}, {pred(c, 0.7)})});
  ASSERT_EQ(m.thresholds.size(), 6u);
  EXPECT_EQ(m.total_gt, 3u);
  for (const auto& t : m.thresholds) {
    EXPECT_NEAR(t.ap, std::pow(3.0 / (3.0 + e), 2), 1e-15) << t.threshold_mm;
    EXPECT_EQ(t.recall, 3.0 / (3.0 + e));
    EXPECT_EQ(t.true_positives, 3u);
    EXPECT_EQ(t.false_positives, 0u);
  }
  EXPECT_EQ(m.mpjpe_mm, 0.0);
  EXPECT_EQ(m.recall_500mm, 1.0);
  // gt_id is global: frame 1's only person is id 2.
  ASSERT_EQ(m.entries.size(), 3u);
  EXPECT_EQ(m.entries[2].gt_id, 2);
}

// Catches a recall that ignores missed GT persons: one of two persons predicted exactly.
TEST(Panoptic, OneMissedPerson) {
  const auto a = panoptic_person(0), b = panoptic_person(2000);
  const auto m = evaluate({frame({gt(a), gt(b)}, {pred(b, 0.9)})});
  for (const auto& t : m.thresholds) {
    EXPECT_NEAR(t.ap, (1.0 / (2.0 + e)) * (1.0 / (1.0 + e)), 1e-15);
    EXPECT_EQ(t.recall, 1.0 / (2.0 + e));
  }
  EXPECT_EQ(m.entries.at(0).gt_id, 1);
  EXPECT_EQ(m.mpjpe_mm, 0.0);
  EXPECT_EQ(m.recall_500mm, 0.5);
}

// Catches duplicates counted as TPs: the second prediction of the same person is an FP, and the
// MPJPE counts only the first (higher-score) match.
TEST(Panoptic, DuplicatePredictions) {
  const auto a = panoptic_person(0);
  const auto m = evaluate({frame({gt(a)}, {pred(shifted(a, 3, 4, 0), 0.9),      // 5 mm
                                           pred(shifted(a, 6, 8, 0), 0.8)})});  // 10 mm
  const auto& t25 = m.thresholds.at(0);
  EXPECT_EQ(t25.true_positives, 1u);
  EXPECT_EQ(t25.false_positives, 1u);
  // recall [r, r] with r = 1/(1+e); precision [1/(1+e), 1/(2+e)]; one recall step.
  EXPECT_NEAR(t25.ap, (1.0 / (1.0 + e)) * (1.0 / (1.0 + e)), 1e-15);
  EXPECT_EQ(t25.recall, 1.0 / (1.0 + e));
  EXPECT_EQ(m.mpjpe_mm, 5.0);
  EXPECT_EQ(m.mpjpe_matched, 1u);
  EXPECT_EQ(m.recall_500mm, 1.0);
}

// Catches matching by best distance instead of by score order: the higher-scored duplicate is
// 40 mm off, the lower-scored one 5 mm. At 25 mm the first is an FP and the second a TP (precision
// 1/(2+e) at the only recall step); at 50 mm the first claims the person and the better one is an
// FP; MPJPE is 40, not 5.
TEST(Panoptic, DuplicateWithHigherScoreClaimsFirst) {
  const auto a = panoptic_person(0);
  const auto m = evaluate({frame({gt(a)}, {pred(shifted(a, 24, 32, 0), 0.9),    // 40 mm
                                           pred(shifted(a, 3, 4, 0), 0.8)})});  // 5 mm
  EXPECT_NEAR(m.thresholds.at(0).ap, (1.0 / (1.0 + e)) * (1.0 / (2.0 + e)), 1e-15);
  EXPECT_NEAR(m.thresholds.at(1).ap, (1.0 / (1.0 + e)) * (1.0 / (1.0 + e)), 1e-15);
  EXPECT_EQ(m.mpjpe_mm, 40.0);
}

// Catches an unstable sort: with equal scores the insertion order (frame, then row) decides.
// The 40 mm row comes first, so at 25 mm the 5 mm row is the TP at position 2 (AP ~ 0.5), not
// at position 1 (AP ~ 1).
TEST(Panoptic, TiesKeepInsertionOrder) {
  const auto a = panoptic_person(0);
  const auto m = evaluate(
      {frame({gt(a)}, {pred(shifted(a, 24, 32, 0), 0.5), pred(shifted(a, 3, 4, 0), 0.5)})});
  EXPECT_NEAR(m.thresholds.at(0).ap, (1.0 / (1.0 + e)) * (1.0 / (2.0 + e)), 1e-15);
  EXPECT_EQ(m.mpjpe_mm, 40.0);
  ASSERT_EQ(m.sorted_order.size(), 2u);
  EXPECT_EQ(m.sorted_order[0], 0u);
  // Across frames too: frame 0's entries precede frame 1's on equal scores.
  const auto b = panoptic_person(3000);
  const auto m2 = evaluate(
      {frame({gt(a)}, {pred(shifted(a, 24, 32, 0), 0.5)}), frame({gt(b)}, {pred(b, 0.5)})});
  EXPECT_EQ(m2.sorted_order, (std::vector<std::size_t>{0, 1}));
}

// Catches re-assignment to another GT person: the second prediction's nearest person is already
// claimed, so it is an FP even though it lies within the threshold of the other person.
TEST(Panoptic, ClaimedNearestPersonIsNotReassigned) {
  const auto a = panoptic_person(0), b = panoptic_person(300);
  const auto m =
      evaluate({frame({gt(a), gt(b)}, {pred(a, 0.9), pred(shifted(a, 100, 0, 0), 0.8)})});
  ASSERT_EQ(m.entries.size(), 2u);
  EXPECT_EQ(m.entries[1].gt_id, 0);
  EXPECT_EQ(m.entries[1].mpjpe_mm, 100.0);
  const auto& t150 = m.thresholds.at(5);
  EXPECT_EQ(t150.true_positives, 1u);
  EXPECT_EQ(t150.false_positives, 1u);
  EXPECT_EQ(t150.recall, 1.0 / (2.0 + e));
  EXPECT_EQ(m.recall_500mm, 0.5);
}

// Catches thresholds applied non-strictly or to the wrong entries: matches at 5, 30 and 60 mm and
// one far false positive ranked second. Each AP is written out from the definition.
TEST(Panoptic, ThresholdSweep) {
  const auto a = panoptic_person(0), b = panoptic_person(2000), c = panoptic_person(4000);
  const auto far = panoptic_person(20000, 20000);
  const auto m =
      evaluate({frame({gt(a), gt(b), gt(c)}, {pred(shifted(a, 3, 4, 0), 0.9), pred(far, 0.85),
                                              pred(shifted(b, 18, 24, 0), 0.8),      // 30 mm
                                              pred(shifted(c, 36, 48, 0), 0.7)})});  // 60 mm
  const double r = 1.0 / (3.0 + e);
  const double ap25 = r * (1.0 / (1.0 + e));
  const double ap50 = r * (1.0 / (1.0 + e)) + r * (2.0 / (3.0 + e));
  const double ap75 = r * (1.0 / (1.0 + e)) + 2.0 * r * (3.0 / (4.0 + e));
  const double expected[6] = {ap25, ap50, ap75, ap75, ap75, ap75};
  const double recall[6] = {1 / (3 + e), 2 / (3 + e), 3 / (3 + e),
                            3 / (3 + e), 3 / (3 + e), 3 / (3 + e)};
  ASSERT_EQ(m.thresholds.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(m.thresholds[i].ap, expected[i], 1e-15) << m.thresholds[i].threshold_mm;
    EXPECT_EQ(m.thresholds[i].recall, recall[i]) << m.thresholds[i].threshold_mm;
  }
  EXPECT_NEAR(ap25, 1.0 / 3.0, 1e-5);
  EXPECT_NEAR(ap50, 5.0 / 9.0, 1e-5);
  EXPECT_NEAR(ap75, 5.0 / 6.0, 1e-5);
  // A threshold equal to a distance does not match it (mpjpe < t is strict).
  ev::PanopticOptions strict;
  strict.thresholds_mm = {30.0, 30.000001};
  const auto s = evaluate({frame({gt(b)}, {pred(shifted(b, 18, 24, 0), 0.8)})}, strict);
  EXPECT_EQ(s.thresholds[0].true_positives, 0u);
  EXPECT_EQ(s.thresholds[1].true_positives, 1u);
  // MPJPE is the mean over matched persons, not over joints.
  EXPECT_NEAR(m.mpjpe_mm, (5.0 + 30.0 + 60.0) / 3.0, 1e-12);
  EXPECT_EQ(m.recall_500mm, 1.0);
}

// Catches rows kept by score instead of by the valid flag, and frames without GT counted: a
// dropped exact row, a row in a GT-less frame and their absence give identical metrics.
TEST(Panoptic, DroppedRowsAndFramesWithoutGtAreIgnored) {
  const auto a = panoptic_person(0);
  const auto base = evaluate({frame({gt(a)}, {pred(shifted(a, 24, 32, 0), 0.5)})});
  const auto m = evaluate({frame({}, {pred(a, 0.99)}),
                           frame({gt(a)}, {pred(a, 0.95, -1.0), pred(shifted(a, 24, 32, 0), 0.5),
                                           pred(a, 0.1, -1.0)})});
  EXPECT_EQ(m.frames_without_gt, 1u);
  EXPECT_EQ(m.dropped_rows, 2u);
  EXPECT_EQ(m.entries.size(), 1u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(m.thresholds[i].ap, base.thresholds[i].ap);
  EXPECT_EQ(m.mpjpe_mm, 40.0);
}

// Catches distances over invisible joints: junk GT coordinates of invisible joints are ignored,
// each GT person with its own mask.
TEST(Panoptic, InvisibleJointsAreIgnored) {
  auto a = panoptic_person(0);
  GtPerson g = gt(a);
  g.visible.assign(15, 1);
  g.visible[5] = g.visible[11] = 0;
  g.joints_mm[5] = {0, 0, 0};
  g.joints_mm[11] = {9000, 9000, 9000};
  auto p = shifted(a, 3, 4, 0);
  p[5] = {-5000, 0, 0};
  const auto m = evaluate({frame({g}, {pred(p, 0.9)})});
  EXPECT_EQ(m.entries.at(0).mpjpe_mm, 5.0);
}

// Catches a crash or garbage when nothing is kept: AP 0, recall 0, MPJPE inf.
TEST(Panoptic, NoKeptRows) {
  const auto a = panoptic_person(0);
  const auto m = evaluate({frame({gt(a)}, {pred(a, 0.9, -1.0)})});
  for (const auto& t : m.thresholds) {
    EXPECT_EQ(t.ap, 0.0);
    EXPECT_EQ(t.recall, 0.0);
  }
  EXPECT_TRUE(std::isinf(m.mpjpe_mm));
  EXPECT_EQ(m.recall_500mm, 0.0);
}

// Catches the official division by zero turned into a crash: no GT at all is a clear error.
TEST(Panoptic, NoGroundTruthIsAnError) {
  const auto r = ev::evaluate_panoptic({frame({}, {pred(panoptic_person(0), 0.9)})});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no frame has a ground-truth person"), std::string::npos);
}

// Catches joint-count mismatches read out of bounds.
TEST(Panoptic, JointCountMismatchIsAnError) {
  auto short_pred = panoptic_person(0);
  short_pred.pop_back();
  const auto r = ev::evaluate_panoptic({frame({gt(panoptic_person(0))}, {pred(short_pred, 0.9)})});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("pred row 0"), std::string::npos) << r.error().message;
}

// Catches a GT person without visible joints breaking argmin: its distance is NaN and, as in
// numpy, the first NaN wins argmin, so the entry's mpjpe is NaN and it is never a TP.
TEST(Panoptic, PersonWithoutVisibleJointsGivesNan) {
  const auto a = panoptic_person(0);
  GtPerson blind = gt(panoptic_person(5000));
  blind.visible.assign(15, 0);
  const auto m = evaluate({frame({gt(a), blind}, {pred(a, 0.9)})});
  ASSERT_EQ(m.entries.size(), 1u);
  EXPECT_TRUE(std::isnan(m.entries[0].mpjpe_mm));
  EXPECT_EQ(m.entries[0].gt_id, 1);
  EXPECT_EQ(m.thresholds[0].true_positives, 0u);
}
