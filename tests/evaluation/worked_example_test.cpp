// The worked examples of docs/evaluation.md (tests/evaluation/data/worked_*.json): the values
// the document derives by hand must be what the code computes.
#include <gtest/gtest.h>

#include <string>

#include "mvpd/evaluation/input.hpp"
#include "mvpd/evaluation/panoptic.hpp"
#include "mvpd/evaluation/pcp.hpp"

namespace ev = mvpd::evaluation;

namespace {

const std::string kData = std::string(MVPD_SOURCE_DIR) + "/tests/evaluation/data/";

}  // namespace

// Catches the document and the code drifting apart on the Panoptic example: 3 persons, hits at
// 5, 30 and 60 mm, a far false positive ranked second, a 10 mm duplicate ranked last, and a
// dropped row.
TEST(WorkedExample, Panoptic) {
  auto input = ev::load_eval_input(kData + "worked_panoptic.json");
  ASSERT_TRUE(input.ok()) << input.error().message;
  auto m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  const double e = 1e-5, r1 = 1.0 / (3.0 + e);
  const double ap25 = r1 * (1.0 / (1.0 + e));
  const double ap50 = ap25 + (2.0 / (3.0 + e) - r1) * (2.0 / (3.0 + e));
  const double ap75 = ap25 + 2.0 * r1 * (3.0 / (4.0 + e));
  EXPECT_NEAR(m->thresholds[0].ap, ap25, 1e-15);
  EXPECT_NEAR(m->thresholds[1].ap, ap50, 1e-15);
  for (int i = 2; i < 6; ++i) EXPECT_NEAR(m->thresholds[i].ap, ap75, 1e-15);
  EXPECT_EQ(m->thresholds[1].true_positives, 2u);
  EXPECT_EQ(m->thresholds[1].false_positives, 3u);
  EXPECT_EQ(m->dropped_rows, 1u);
  EXPECT_NEAR(m->mpjpe_mm, 95.0 / 3.0, 1e-12);
  EXPECT_EQ(m->recall_500mm, 1.0);
  // The rounded values the document prints.
  EXPECT_NEAR(100 * m->thresholds[1].ap, 55.55, 0.005);
  EXPECT_NEAR(100 * m->thresholds[2].ap, 83.33, 0.005);
}

// Catches drift on the Shelf example: actor 1 has one wrong part in frame 0 and a 600 mm miss in
// frame 1 (9 of 20 parts), actor 2 is 100 mm off everywhere (10 of 10), actor 3 is never present
// (0) and still counts in the average of the first three.
TEST(WorkedExample, Shelf) {
  auto input = ev::load_eval_input(kData + "worked_shelf.json");
  ASSERT_TRUE(input.ok()) << input.error().message;
  ev::PcpOptions options;
  options.num_actors = input->num_actors;
  auto m = ev::evaluate_pcp(input->frames, options);
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_EQ(m->actor_pcp.size(), 3u);
  EXPECT_EQ(m->actor_pcp[0], 9.0 / (20.0 + 1e-8));
  EXPECT_EQ(m->actor_pcp[1], 10.0 / (10.0 + 1e-8));
  EXPECT_EQ(m->actor_pcp[2], 0.0);
  EXPECT_NEAR(m->avg_pcp, (0.45 + 1.0 + 0.0) / 3.0, 1e-8);
  EXPECT_EQ(m->match_gt, 2u);
  EXPECT_EQ(m->recall_500mm, 2.0 / (3.0 + 1e-8));
  EXPECT_EQ(m->bone_person_pcp[0][0], 0.0);  // Head of actor 1: wrong in both frames
}

// Catches a confidence sweep that keeps stale flags: on the Panoptic example, T = 0.75 keeps rows
// 0-2 only (the 60 mm hit drops out: AP75 = r1/(1+e) + r1 * 2/(3+e), MPJPE (5 + 30) / 2), and
// T = 0.1 brings back the exact but dropped row of B (score 0.2), which becomes a second TP at
// 25 mm.
TEST(WorkedExample, ConfidenceSweep) {
  auto input = ev::load_eval_input(kData + "worked_panoptic.json");
  ASSERT_TRUE(input.ok()) << input.error().message;
  const double e = 1e-5, r1 = 1.0 / (3.0 + e);

  ev::apply_score_threshold(input->frames, 0.75);
  auto m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->entries.size(), 3u);
  EXPECT_NEAR(m->thresholds[2].ap, r1 / (1.0 + e) + r1 * (2.0 / (3.0 + e)), 1e-15);
  EXPECT_EQ(m->mpjpe_mm, 17.5);

  ev::apply_score_threshold(input->frames, 0.1);
  m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->entries.size(), 6u);
  EXPECT_EQ(m->thresholds[0].true_positives, 2u);

  // A score equal to the threshold (in float32) is not above it.
  ev::apply_score_threshold(input->frames, 0.9);
  EXPECT_FALSE(input->frames[0].pred[0].kept());
}
