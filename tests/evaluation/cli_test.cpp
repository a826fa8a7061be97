// `mvpctl eval` end to end: the real binary on the fixtures and on bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "mvpd_test/process.hpp"

using nlohmann::json;

namespace {

std::filesystem::path fixture_dir(const std::string& name) {
  return mvpd_test::fixture("eval/" + name);
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

double max_abs_diff(const json& a, const json& b) {
  if (a.is_number() && b.is_number()) return std::fabs(a.get<double>() - b.get<double>());
  double worst = 0.0;
  EXPECT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    worst = std::max(worst, max_abs_diff(a[i], b[i]));
  }
  return worst;
}

}  // namespace

// Catches the command not wiring the library: on the Panoptic fixture it prints the paper's
// table and writes JSON equal to expected.json within 1e-9 (the library tests check bits).
TEST(Cli, PanopticFixture) {
  const auto dir = fixture_dir("panoptic-small");
  if (!std::filesystem::exists(dir / "frames.json")) GTEST_SKIP() << dir << " is absent";
  mvpd_test::TempDir tmp;
  const auto r = mvpd_test::run(
      {MVPCTL_PATH, "eval", (dir / "frames.json").string(), "--json", tmp.file("m.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("AP25"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Recall@500"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("87.93"), std::string::npos) << r.out;  // MPJPE in mm
  const json ours = read_json(tmp.file("m.json"));
  const json expected = read_json((dir / "expected.json").string()).at("metrics");
  EXPECT_EQ(ours.at("format"), "panoptic");
  for (const char* key : {"ap", "recall", "mpjpe_mm", "recall_500mm"}) {
    EXPECT_LE(max_abs_diff(ours.at("metrics").at(key), expected.at(key)), 1e-9) << key;
  }
  // The breakdown describes the MPJPE's own matches, in the table and the JSON.
  EXPECT_NE(r.out.find("kept rows per GT person"), std::string::npos) << r.out;
  EXPECT_EQ(ours.at("breakdown").at("matched"), ours.at("counts").at("mpjpe_matched"));
  EXPECT_EQ(ours.at("breakdown").at("widths").size(), 6u);
}

// Catches Shelf-style input evaluated with the wrong protocol.
TEST(Cli, ShelfFixture) {
  const auto dir = fixture_dir("shelf-small");
  if (!std::filesystem::exists(dir / "frames.json")) GTEST_SKIP() << dir << " is absent";
  mvpd_test::TempDir tmp;
  const auto r = mvpd_test::run(
      {MVPCTL_PATH, "eval", (dir / "frames.json").string(), "--json", tmp.file("m.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Actor 4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Upper arms"), std::string::npos) << r.out;
  const json ours = read_json(tmp.file("m.json")).at("metrics");
  const json expected = read_json((dir / "expected.json").string()).at("metrics");
  EXPECT_LE(max_abs_diff(ours.at("actor_pcp"), expected.at("actor_pcp")), 1e-9);
  EXPECT_LE(max_abs_diff(ours.at("avg_pcp"), expected.at("avg_pcp")), 1e-9);
  EXPECT_LE(max_abs_diff(ours.at("recall_500mm"), expected.at("recall_500mm")), 1e-9);
  for (const auto& item : expected.at("bone_person_pcp").items()) {
    EXPECT_LE(max_abs_diff(ours.at("bone_person_pcp").at(item.key()), item.value()), 1e-9)
        << item.key();
  }
}

// Catches --threshold ignored: predictions without "valid" are kept by score (float32 compare);
// with a threshold above every score nothing is kept and AP is 0.
TEST(Cli, ScoreThresholdMode) {
  mvpd_test::TempDir tmp;
  std::string joints = "[";
  for (int j = 0; j < 15; ++j) {
    joints += std::string(j ? ", " : "") + "[0, " + std::to_string(10 * j) + ", " +
              std::to_string(100 * j) + "]";
  }
  joints += "]";
  const std::string file =
      tmp.write("p.json", "[{\"gt\": [{\"joints_mm\": " + joints +
                              "}], \"pred\": [{\"joints_mm\": " + joints + ", \"score\": 0.6}]}]");
  auto r = mvpd_test::run({MVPCTL_PATH, "eval", file, "--threshold", "0.5", "--json", "-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json doc = json::parse(r.out);
  EXPECT_NEAR(doc.at("metrics").at("ap").at(0).get<double>(), 1.0, 1e-4);
  r = mvpd_test::run({MVPCTL_PATH, "eval", file, "--threshold", "0.7", "--json", "-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  doc = json::parse(r.out);
  EXPECT_EQ(doc.at("metrics").at("ap").at(0).get<double>(), 0.0);
  EXPECT_TRUE(doc.at("metrics").at("mpjpe_mm").is_null());  // inf: nothing matched
  // Without a threshold the rows lack "valid": bad input, naming file and place.
  r = mvpd_test::run({MVPCTL_PATH, "eval", file});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(file + ": frames[0].pred[0]: has no \"valid\" flag"), std::string::npos)
      << r.err;
}

// Catches --sweep not re-deriving the flags per threshold: one table line and one JSON point per
// T, with fewer kept rows as T grows (worked example of docs/evaluation.md: 6, 4, 3, 0).
TEST(Cli, ConfidenceSweep) {
  const std::string file =
      std::string(MVPD_SOURCE_DIR) + "/tests/evaluation/data/worked_panoptic.json";
  auto r =
      mvpd_test::run({MVPCTL_PATH, "eval", file, "--sweep", "0.1,0.65,0.75,0.95", "--json", "-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json doc = json::parse(r.out);
  ASSERT_EQ(doc.at("sweep").size(), 4u);
  std::vector<std::size_t> kept;
  for (const json& p : doc.at("sweep")) kept.push_back(p.at("counts").at("num_eval_entries"));
  EXPECT_EQ(kept, (std::vector<std::size_t>{6, 4, 3, 0}));
  EXPECT_EQ(doc.at("sweep").at(0).at("score_threshold"), 0.1);
  r = mvpd_test::run({MVPCTL_PATH, "eval", file, "--sweep", "0.5", "--threshold", "0.5"});
  EXPECT_EQ(r.exit_code, 2);
}

// Catches bad input crashing or exiting 0/1: exit 2 with one line naming file and place.
TEST(Cli, BadInputExitsTwo) {
  mvpd_test::TempDir tmp;
  const std::string file = tmp.write("bad.json", "[{\"gt\": [], \"pred\": [}]");
  auto r = mvpd_test::run({MVPCTL_PATH, "eval", file});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(file + ":1:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("invalid JSON"), std::string::npos) << r.err;
  r = mvpd_test::run({MVPCTL_PATH, "eval", tmp.file("missing.json")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;
  r = mvpd_test::run({MVPCTL_PATH, "eval", file, "--format", "coco"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  // A Panoptic-style fixture forced through PCP: 15 joints are not the Shelf skeleton.
  const auto dir = fixture_dir("panoptic-small");
  if (std::filesystem::exists(dir / "frames.json")) {
    r = mvpd_test::run({MVPCTL_PATH, "eval", (dir / "frames.json").string(), "--format", "shelf"});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("14 Shelf joints"), std::string::npos) << r.err;
  }
}
