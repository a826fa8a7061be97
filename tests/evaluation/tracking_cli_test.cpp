// `mvpctl eval --tracking` end to end: the real binary on the worked tracking example and on
// files without ids.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mvpd_test/process.hpp"

using nlohmann::json;

namespace {

const std::string kWorked =
    std::string(MVPD_SOURCE_DIR) + "/tests/evaluation/data/worked_tracking.json";

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The worked example with every "id" key removed from the predictions (the raw network output).
std::string without_pred_ids() {
  json doc = json::parse(read_text(kWorked));
  for (json& f : doc.at("frames")) {
    for (json& p : f.at("pred")) p.erase("id");
  }
  return doc.dump();
}

}  // namespace

// Catches the flag not wired or the JSON shape drifting from the contract: format
// "tracking" and every required key under "metrics", with the worked example's values; the table
// is printed when the JSON goes to a file.
TEST(TrackingCli, JsonShapeAndTable) {
  mvpd_test::TempDir tmp;
  const auto r =
      mvpd_test::run({MVPCTL_PATH, "eval", "--tracking", kWorked, "--json", tmp.file("t.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("MOTA(%)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("69.23"), std::string::npos) << r.out;  // MOTA 9/13
  EXPECT_NE(r.out.find("Jitter"), std::string::npos) << r.out;
  const json doc = json::parse(read_text(tmp.file("t.json")));
  EXPECT_EQ(doc.at("format"), "tracking");
  const json& m = doc.at("metrics");
  for (const char* key : {"mota", "motp_mm", "idf1", "id_switches", "fragmentations",
                          "false_positives", "misses", "gt_tracks", "pred_tracks"}) {
    EXPECT_TRUE(m.contains(key)) << key;
  }
  EXPECT_DOUBLE_EQ(m.at("mota").get<double>(), 9.0 / 13.0);
  EXPECT_DOUBLE_EQ(m.at("motp_mm").get<double>(), 670.0 / 11.0);
  EXPECT_DOUBLE_EQ(m.at("idf1").get<double>(), 0.64);
  EXPECT_EQ(m.at("id_switches"), 1);
  EXPECT_EQ(m.at("fragmentations"), 1);
  EXPECT_EQ(m.at("false_positives"), 1);
  EXPECT_EQ(m.at("misses"), 2);
  EXPECT_EQ(m.at("gt_tracks"), 3);
  EXPECT_EQ(m.at("pred_tracks"), 4);
  EXPECT_EQ(m.at("threshold_mm"), 500.0);
  EXPECT_EQ(m.at("predictions"), "tracked");
  EXPECT_DOUBLE_EQ(m.at("jitter_mm_per_frame2").get<double>(), 32.0);
}

// Catches --recall-mm not reaching the tracking match: at 55 mm A's 60 mm poses (frames 4, 5)
// and B's 100 mm ones (frames 0-2) no longer match: 7 misses with C and A's frame 2, and their
// 5 rows plus the duplicate are 6 false positives.
TEST(TrackingCli, RecallMmIsTheMatchDistance) {
  const auto r = mvpd_test::run(
      {MVPCTL_PATH, "eval", "--tracking", kWorked, "--recall-mm", "55", "--json", "-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json m = json::parse(r.out).at("metrics");
  EXPECT_EQ(m.at("threshold_mm"), 55.0);
  EXPECT_EQ(m.at("misses"), 7);
  EXPECT_EQ(m.at("false_positives"), 6);
  EXPECT_EQ(m.at("id_switches"), 0);  // B's first match is now pred 3: nothing to switch from
}

// Catches files without ids evaluated as if tracked: exit 2 and one sentence naming the file and
// the place; --raw-predictions accepts them and writes the identity values as null; a GT without
// ids is refused in both modes.
TEST(TrackingCli, MissingIdsExitTwo) {
  mvpd_test::TempDir tmp;
  const std::string raw = tmp.write("raw.json", without_pred_ids());
  auto r = mvpd_test::run({MVPCTL_PATH, "eval", "--tracking", raw});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(raw + ": frames[0].pred[0]: has no track id"), std::string::npos) << r.err;

  r = mvpd_test::run({MVPCTL_PATH, "eval", "--tracking", "--raw-predictions", raw, "--json", "-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json m = json::parse(r.out).at("metrics");
  EXPECT_EQ(m.at("predictions"), "untracked");
  EXPECT_TRUE(m.at("mota").is_null());
  EXPECT_TRUE(m.at("idf1").is_null());
  EXPECT_TRUE(m.at("id_switches").is_null());
  EXPECT_EQ(m.at("misses"), 2);
  EXPECT_DOUBLE_EQ(m.at("jitter_mm_per_frame2").get<double>(), 41.0);

  // The Panoptic worked example has no ids at all.
  const std::string panoptic =
      std::string(MVPD_SOURCE_DIR) + "/tests/evaluation/data/worked_panoptic.json";
  for (bool raw_mode : {false, true}) {
    std::vector<std::string> argv{MVPCTL_PATH, "eval", "--tracking", panoptic};
    if (raw_mode) argv.push_back("--raw-predictions");
    r = mvpd_test::run(argv);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("frames[0].gt[0]: has no \"id\""), std::string::npos) << r.err;
  }
  r = mvpd_test::run({MVPCTL_PATH, "eval", "--raw-predictions", panoptic});
  EXPECT_EQ(r.exit_code, 2);
  r = mvpd_test::run({MVPCTL_PATH, "eval", "--tracking", kWorked, "--sweep", "0.5"});
  EXPECT_EQ(r.exit_code, 2);
}
