// The fixtures made by running the official MvP evaluation code (see the README in each fixture
// folder): our metrics must equal expected.json. Each comparison prints the largest absolute
// difference; numpy's summation is emulated, so we require bit equality.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "mvpd/evaluation/input.hpp"
#include "mvpd/evaluation/panoptic.hpp"
#include "mvpd/evaluation/pcp.hpp"
#include "mvpd/evaluation/report.hpp"
#include "mvpd_test/process.hpp"

namespace ev = mvpd::evaluation;
using nlohmann::json;

namespace {

std::filesystem::path fixture_dir(const std::string& name) {
  return mvpd_test::fixture("eval/" + name);
}

#define REQUIRE_FIXTURE(name)                                                              \
  if (!std::filesystem::exists(fixture_dir(name) / "expected.json")) {                     \
    GTEST_SKIP() << "fixture " << fixture_dir(name) << " is absent (set MVPD_SHARED_DIR)"; \
  }

json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// Largest |a - b| over two equally long lists, reported on stdout.
double max_abs_diff(const std::string& what, const std::vector<double>& ours, const json& theirs) {
  EXPECT_EQ(ours.size(), theirs.size()) << what;
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(ours.size(), theirs.size()); ++i) {
    worst = std::max(worst, std::fabs(ours[i] - theirs[i].get<double>()));
    EXPECT_EQ(ours[i], theirs[i].get<double>()) << what << "[" << i << "]";
  }
  std::cout << "  " << what << ": max |ours - official| = " << worst << "\n";
  return worst;
}

}  // namespace

// Catches any deviation from Panoptic.evaluate: AP and recall per threshold, MPJPE, Recall@500.
TEST(Fixture, PanopticSmallMatchesOfficialCode) {
  REQUIRE_FIXTURE("panoptic-small");
  auto input = ev::load_eval_input((fixture_dir("panoptic-small") / "frames.json").string());
  ASSERT_TRUE(input.ok()) << input.error().message;
  EXPECT_EQ(input->style, ev::Style::kPanoptic) << input->style_reason;
  auto m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  const json expected = read_json(fixture_dir("panoptic-small") / "expected.json");
  const json& em = expected.at("metrics");

  std::vector<double> ap, recall;
  for (const auto& t : m->thresholds) {
    ap.push_back(t.ap);
    recall.push_back(t.recall);
  }
  max_abs_diff("ap", ap, em.at("ap"));
  max_abs_diff("recall", recall, em.at("recall"));
  max_abs_diff("mpjpe_mm", {m->mpjpe_mm}, json::array({em.at("mpjpe_mm")}));
  max_abs_diff("recall_500mm", {m->recall_500mm}, json::array({em.at("recall_500mm")}));
  EXPECT_EQ(m->total_gt, expected.at("counts").at("total_gt").get<std::size_t>());
  EXPECT_EQ(m->entries.size(), expected.at("counts").at("num_eval_entries").get<std::size_t>());
}

// Catches wrong matching, distances or tie order in the per-prediction eval_list itself.
TEST(Fixture, PanopticSmallEvalListMatchesOfficialCode) {
  REQUIRE_FIXTURE("panoptic-small");
  auto input = ev::load_eval_input((fixture_dir("panoptic-small") / "frames.json").string());
  ASSERT_TRUE(input.ok()) << input.error().message;
  auto m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok()) << m.error().message;
  const json expected = read_json(fixture_dir("panoptic-small") / "expected.json");
  const json& entries = expected.at("eval_list").at("entries");
  ASSERT_EQ(m->entries.size(), entries.size());
  std::vector<double> mpjpe;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const ev::EvalEntry& e = m->entries[i];
    EXPECT_EQ(input->frames[e.frame_index].frame, entries[i].at("frame").get<std::int64_t>()) << i;
    EXPECT_EQ(e.row, entries[i].at("row").get<std::size_t>()) << i;
    EXPECT_EQ(e.gt_id, entries[i].at("gt_id").get<std::int64_t>()) << i;
    EXPECT_EQ(e.score, entries[i].at("score").get<double>()) << i;
    mpjpe.push_back(e.mpjpe_mm);
  }
  json official_mpjpe = json::array();
  for (const json& e : entries) official_mpjpe.push_back(e.at("mpjpe"));
  max_abs_diff("eval_list mpjpe", mpjpe, official_mpjpe);
  EXPECT_EQ(m->sorted_order,
            expected.at("eval_list").at("sorted_order").get<std::vector<std::size_t>>());
}

// Catches a sort that is not stable: the fixture's tie diagnostic gives the official values with
// ties broken the other way, which differ; ours must not be those.
TEST(Fixture, PanopticSmallTieOrderMatters) {
  REQUIRE_FIXTURE("panoptic-small");
  auto input = ev::load_eval_input((fixture_dir("panoptic-small") / "frames.json").string());
  ASSERT_TRUE(input.ok()) << input.error().message;
  auto m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok());
  const json expected = read_json(fixture_dir("panoptic-small") / "expected.json");
  const double reversed = expected.at("tie_diagnostic").at("mpjpe_if_ties_reversed").get<double>();
  EXPECT_GT(std::fabs(m->mpjpe_mm - reversed), 1.0);
}

// Catches any deviation from Shelf.evaluate (and Campus.evaluate, the same code).
TEST(Fixture, ShelfSmallMatchesOfficialCode) {
  REQUIRE_FIXTURE("shelf-small");
  for (auto style : {ev::Style::kShelf, ev::Style::kCampus}) {
    ev::InputOptions options;
    if (style == ev::Style::kCampus) options.style = style;
    auto input =
        ev::load_eval_input((fixture_dir("shelf-small") / "frames.json").string(), options);
    ASSERT_TRUE(input.ok()) << input.error().message;
    EXPECT_EQ(input->style, style) << input->style_reason;
    auto m = ev::evaluate_pcp(input->frames);
    ASSERT_TRUE(m.ok()) << m.error().message;
    const json expected = read_json(fixture_dir("shelf-small") / "expected.json");
    const json& em = expected.at("metrics");
    std::cout << ev::style_name(style) << ":\n";
    max_abs_diff("actor_pcp", m->actor_pcp, em.at("actor_pcp"));
    max_abs_diff("avg_pcp", {m->avg_pcp}, json::array({em.at("avg_pcp")}));
    const auto& groups = ev::pcp_bone_groups();
    double worst = 0.0;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      worst = std::max(
          worst, max_abs_diff(std::string("bone_person_pcp ") + groups[g].name,
                              m->bone_person_pcp[g], em.at("bone_person_pcp").at(groups[g].name)));
    }
    max_abs_diff("recall_500mm", {m->recall_500mm}, json::array({em.at("recall_500mm")}));
    EXPECT_EQ(m->actor_pcp.size(), expected.at("num_actors").get<std::size_t>());
    EXPECT_EQ(m->frames_without_predictions, 0u);
  }
}

// Catches the JSON report drifting from expected.json's key names and values.
TEST(Fixture, JsonReportUsesTheFixtureKeys) {
  REQUIRE_FIXTURE("panoptic-small");
  auto input = ev::load_eval_input((fixture_dir("panoptic-small") / "frames.json").string());
  ASSERT_TRUE(input.ok());
  auto m = ev::evaluate_panoptic(input->frames);
  ASSERT_TRUE(m.ok());
  const json ours = ev::to_json(*m).at("metrics");
  const json expected = read_json(fixture_dir("panoptic-small") / "expected.json").at("metrics");
  for (const char* key :
       {"ap", "recall", "ap_by_threshold", "recall_by_threshold", "mpjpe_mm", "recall_500mm"}) {
    EXPECT_EQ(ours.at(key), expected.at(key)) << key;
  }
}
