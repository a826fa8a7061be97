// The error breakdown under the Panoptic table, on hand-made poses whose centre, shape and widths
// are known exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "builders.hpp"
#include "mvpd/evaluation/breakdown.hpp"
#include "mvpd/evaluation/panoptic.hpp"

namespace ev = mvpd::evaluation;
using namespace mvpd_eval_test;

namespace {

Frame frame(std::vector<GtPerson> gts, std::vector<PredRow> preds) {
  Frame f;
  f.gt = std::move(gts);
  f.pred = std::move(preds);
  return f;
}

ev::PoseBreakdown breakdown(const std::vector<Frame>& frames) {
  auto m = ev::evaluate_panoptic(frames);
  EXPECT_TRUE(m.ok());
  auto b = ev::pose_breakdown(frames, *m, 500.0);
  EXPECT_TRUE(b.ok()) << (b.ok() ? "" : b.error().message);
  return b.ok() ? *b : ev::PoseBreakdown{};
}

// Every joint scaled by k about the pose's own centre.
std::vector<Point3> scaled(std::vector<Point3> joints, double k) {
  Point3 c{0, 0, 0};
  for (const Point3& p : joints)
    for (int i = 0; i < 3; ++i) c[i] += p[i] / static_cast<double>(joints.size());
  for (Point3& p : joints)
    for (int i = 0; i < 3; ++i) p[i] = c[i] + k * (p[i] - c[i]);
  return joints;
}

}  // namespace

// Catches a centre error that absorbs the shape (or the reverse): a pose shifted by (30, 40, 0)
// is 50 mm off in its centre and exact in its shape, with the offset on x and y and widths right.
TEST(Breakdown, ShiftIsCentreErrorOnly) {
  const auto a = panoptic_person(0);
  const auto b = breakdown({frame({gt(a)}, {pred(shifted(a, 30, 40, 0), 0.9)})});
  EXPECT_EQ(b.matched, 1u);
  EXPECT_NEAR(b.centre_error_mm, 50.0, 1e-9);
  EXPECT_NEAR(b.centred_mpjpe_mm, 0.0, 1e-9);
  EXPECT_NEAR(b.mean_offset_mm[0], 30.0, 1e-9);
  EXPECT_NEAR(b.mean_offset_mm[1], 40.0, 1e-9);
  EXPECT_NEAR(b.mean_offset_mm[2], 0.0, 1e-9);
  ASSERT_EQ(b.per_joint_mm.size(), 15u);
  for (double e : b.per_joint_mm) EXPECT_NEAR(e, 50.0, 1e-9);
  ASSERT_EQ(b.widths.size(), 6u);
  for (const auto& w : b.widths) EXPECT_NEAR(w.ratio, 1.0, 1e-12) << w.name;
}

// Catches widths measured on the wrong joints or not against the truth: a pose shrunk to 0.8
// about its centre reads every width at 0.8 of the true one, with no centre error and a shape
// error equal to 0.2 of the joints' mean distance from the centre.
TEST(Breakdown, ShrunkPoseReadsNarrowWidths) {
  const auto a = panoptic_person(1000, 500);
  const auto b = breakdown({frame({gt(a)}, {pred(scaled(a, 0.8), 0.9)})});
  EXPECT_NEAR(b.centre_error_mm, 0.0, 1e-9);
  double spread = 0.0;
  Point3 c{0, 0, 0};
  for (const Point3& p : a)
    for (int i = 0; i < 3; ++i) c[i] += p[i] / 15.0;
  for (const Point3& p : a)
    spread +=
        std::sqrt(std::pow(p[0] - c[0], 2) + std::pow(p[1] - c[1], 2) + std::pow(p[2] - c[2], 2)) /
        15.0;
  EXPECT_NEAR(b.centred_mpjpe_mm, 0.2 * spread, 1e-9);
  const auto& shoulders = b.widths.at(0);
  EXPECT_EQ(shoulders.name, "shoulders");
  EXPECT_NEAR(shoulders.gt_mm, std::sqrt(60.0 * 60.0 + 600.0 * 600.0), 1e-9);
  for (const auto& w : b.widths) EXPECT_NEAR(w.ratio, 0.8, 1e-12) << w.name;
}

// Catches duplicates hidden by the one-to-one match: two kept rows for one person count as two
// rows per person though only one pose is described; a dropped row counts for nothing.
TEST(Breakdown, CountsDuplicateRows) {
  const auto a = panoptic_person(0), c = panoptic_person(3000);
  const auto b = breakdown({frame({gt(a), gt(c)}, {pred(a, 0.9), pred(shifted(a, 100, 0, 0), 0.8),
                                                   pred(c, 0.7), pred(c, 0.6, -1.0)})});
  EXPECT_EQ(b.matched, 2u);
  EXPECT_EQ(b.kept_rows, 3u);
  EXPECT_EQ(b.gt_persons, 2u);
  EXPECT_NEAR(b.rows_per_gt_person, 1.5, 1e-12);
  EXPECT_NEAR(b.centre_error_mm, 0.0, 1e-9);  // the better-scored, exact row is the match
}

// Catches joints the GT marks invisible entering the figures: a wildly wrong invisible joint
// changes nothing, and its per-joint error is undefined (no person sees it).
TEST(Breakdown, IgnoresInvisibleJoints) {
  auto a = gt(panoptic_person(0));
  a.visible.assign(15, 1);
  a.visible[5] = 0;
  auto p = panoptic_person(0);
  p[5] = {5000, 5000, 5000};
  const auto b = breakdown({frame({a}, {pred(p, 0.9)})});
  EXPECT_NEAR(b.centre_error_mm, 0.0, 1e-9);
  EXPECT_NEAR(b.centred_mpjpe_mm, 0.0, 1e-9);
  EXPECT_TRUE(std::isnan(b.per_joint_mm[5]));
  EXPECT_EQ(b.widths.at(2).name, "wrists");
  EXPECT_EQ(b.widths.at(2).count, 0u);
}
