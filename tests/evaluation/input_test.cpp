// The JSON input of `mvpctl eval`: accepted forms, auto-detection, the score threshold, and one
// clear message naming file and place for every kind of bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "mvpd/evaluation/input.hpp"

namespace ev = mvpd::evaluation;

namespace {

std::string joints(int n, double x = 0.0) {
  std::string s = "[";
  for (int j = 0; j < n; ++j) {
    if (j) s += ", ";
    s += "[" + std::to_string(x) + ", " + std::to_string(10 * j) + ", " + std::to_string(100 * j) +
         "]";
  }
  return s + "]";
}

std::string panoptic_frame(int n = 15) {
  std::string vis = "1";
  for (int j = 1; j < n; ++j) vis += ", 1";
  return "{\"frame\": 7, \"gt\": [{\"joints_mm\": " + joints(n) + ", \"vis\": [" + vis +
         "]}], \"pred\": [{\"joints_mm\": " + joints(n) + ", \"score\": 0.5, \"valid\": 0}]}";
}

}  // namespace

// Catches the fixtures' layout being rejected or misdetected: a top-level list with "vis" is
// Panoptic-style, and the frame label is kept.
TEST(Input, PanopticListIsAccepted) {
  auto r = ev::parse_eval_input("[" + panoptic_frame() + "]", "x.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->style, ev::Style::kPanoptic);
  EXPECT_EQ(r->num_joints, 15u);
  ASSERT_EQ(r->frames.size(), 1u);
  EXPECT_EQ(r->frames[0].frame, 7);
  EXPECT_EQ(r->frames[0].gt[0].visible.size(), 15u);
  EXPECT_TRUE(r->frames[0].pred[0].kept());
}

// Catches the tracker's inputs lost on the way in (what `mvpctl track` replays): a frame's
// "stamp_ns" and a row's "joint_scores" are kept as given, and their absence reads as -1 / empty.
TEST(Input, StampsAndJointScoresAreKept) {
  const std::string with =
      "[{\"frame\": 2, \"stamp_ns\": 66666667, \"gt\": [], \"pred\": "
      "[{\"joints_mm\": " +
      joints(2) + ", \"score\": 0.5, \"valid\": 0, \"joint_scores\": [0.25, 1]}]}, " +
      panoptic_frame(2) + "]";
  auto r = ev::parse_eval_input(with, "x.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->frames[0].stamp_ns, 66666667);
  EXPECT_EQ(r->frames[0].pred[0].joint_scores, (std::vector<double>{0.25, 1.0}));
  EXPECT_EQ(r->frames[1].stamp_ns, -1);
  EXPECT_TRUE(r->frames[1].pred[0].joint_scores.empty());
}

// Catches the appearance descriptor lost or misread on the way in: values kept, null (a bone no
// camera saw) read as NaN, absence as empty.
TEST(Input, AppearanceIsKept) {
  const std::string with = "[{\"frame\": 2, \"gt\": [], \"pred\": [{\"joints_mm\": " + joints(2) +
                           ", \"score\": 0.5, \"valid\": 0, \"appearance\": [0.25, 1, 0, null, "
                           "null, null]}]}, " +
                           panoptic_frame(2) + "]";
  auto r = ev::parse_eval_input(with, "x.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& a = r->frames[0].pred[0].appearance;
  ASSERT_EQ(a.size(), 6u);
  EXPECT_EQ(a[0], 0.25);
  EXPECT_EQ(a[1], 1.0);
  EXPECT_EQ(a[2], 0.0);
  for (int i = 3; i < 6; ++i) EXPECT_TRUE(std::isnan(a[i]));
  EXPECT_TRUE(r->frames[1].pred[0].appearance.empty());
}

// Catches Shelf-style files misread: "actor", null joints and "joints_m" (metres, times 1000.0)
// all mean Shelf-style; a null slot is an absent actor.
TEST(Input, ShelfStyleIsDetected) {
  std::string j14m = "[";
  for (int j = 0; j < 14; ++j) j14m += std::string(j ? ", " : "") + "[0.00123, 1.5, 0.25]";
  j14m += "]";
  const std::string doc =
      "[{\"gt\": [{\"actor\": 0, \"joints_m\": " + j14m +
      "}, {\"actor\": 1, \"joints_m\": null}], \"pred\": [{\"joints_mm\": " + joints(14) +
      ", \"score\": 0.2, \"valid\": -1}]}]";
  auto r = ev::parse_eval_input(doc, "s.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->style, ev::Style::kShelf);
  ASSERT_EQ(r->frames[0].gt.size(), 2u);
  EXPECT_FALSE(r->frames[0].gt[1].present());
  EXPECT_EQ(r->frames[0].gt[1].actor, 1);
  EXPECT_EQ(r->frames[0].gt[0].joints_mm[0][0], 0.00123 * 1000.0);
  EXPECT_FALSE(r->frames[0].pred[0].kept());
}

// Catches the object form or --format being ignored.
TEST(Input, ObjectFormAndExplicitFormat) {
  const std::string doc =
      "{\"format\": \"campus\", \"num_actors\": 3, \"frames\": [{\"gt\": "
      "[{\"joints_mm\": " +
      joints(14) + "}], \"pred\": [{\"joints_mm\": " + joints(14) +
      ", \"score\": 0.5, \"valid\": 0}]}]}";
  auto r = ev::parse_eval_input(doc, "c.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->style, ev::Style::kCampus);
  EXPECT_EQ(r->num_actors, 3u);
  ev::InputOptions o;
  o.style = ev::Style::kPanoptic;
  r = ev::parse_eval_input(doc, "c.json", o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->style, ev::Style::kPanoptic);
}

// Catches a threshold compared in double: validate_3d compares in float32, so a score of 0.3 is
// not above 0.3, while 0.3000001 is; rows with "valid" keep it unless all rows are re-thresholded.
TEST(Input, ScoreThresholdLikeValidate3d) {
  auto row = [](const std::string& extra) {
    return "{\"joints_mm\": " + joints(15) + ", \"score\": " + extra + "}";
  };
  const std::string doc = "[{\"gt\": [{\"joints_mm\": " + joints(15) + "}], \"pred\": [" +
                          row("0.3") + ", " + row("0.3000001") + ", " + row("0.9, \"valid\": -1") +
                          "]}]";
  ev::InputOptions o;
  EXPECT_FALSE(ev::parse_eval_input(doc, "t.json", o).ok());
  o.score_threshold = 0.3;
  auto r = ev::parse_eval_input(doc, "t.json", o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->frames[0].pred[0].kept());
  EXPECT_TRUE(r->frames[0].pred[1].kept());
  EXPECT_FALSE(r->frames[0].pred[2].kept());
  o.threshold_all_rows = true;
  r = ev::parse_eval_input(doc, "t.json", o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->frames[0].pred[2].kept());
}

// Catches double-precision predictions where the official code holds float32: a coordinate of
// 0.1 mm becomes float(0.1).
TEST(Input, PredictionsAreRoundedToFloat32) {
  const std::string doc =
      "[{\"gt\": [{\"joints_mm\": [[0.1, 0, 0]]}], \"pred\": [{\"joints_mm\": "
      "[[0.1, 0, 0]], \"score\": 0.1, \"valid\": 0}]}]";
  auto r = ev::parse_eval_input(doc, "f.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->frames[0].gt[0].joints_mm[0][0], 0.1);
  EXPECT_EQ(r->frames[0].pred[0].joints_mm[0][0], static_cast<double>(0.1f));
  EXPECT_EQ(r->frames[0].pred[0].score, static_cast<double>(0.1f));
}

struct BadCase {
  const char* name;
  std::string text;
  const char* expected;  // substring of the message, after "bad.json"
};

// Keeps the ctest names stable (gtest would print the parameter's bytes).
void PrintTo(const BadCase& c, std::ostream* os) {
  *os << c.name;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

// Catches vague or place-less messages (and crashes) on each kind of bad input.
TEST_P(BadInput, OneSentenceWithFileAndPlace) {
  const BadCase& c = GetParam();
  auto r = ev::parse_eval_input(c.text, "bad.json");
  ASSERT_FALSE(r.ok()) << c.name;
  const std::string& msg = r.error().message;
  EXPECT_EQ(msg.rfind("bad.json", 0), 0u) << msg;
  EXPECT_NE(msg.find(c.expected), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Evaluation, BadInput,
    ::testing::Values(
        BadCase{"syntax", "[{\"gt\": [],\n  \"pred\": [}]", "bad.json:2:12: invalid JSON"},
        BadCase{"not a list", "42", "top level: expected a list of frames"},
        BadCase{"overflow", "[{\"gt\": [{\"joints_mm\": [[1e400, 0, 0]]}], \"pred\": []}]",
                "bad.json: invalid JSON: number overflow parsing '1e400'"},
        BadCase{"empty", "[]", "frames: the list of frames is empty"},
        BadCase{"no pred", "[{\"gt\": []}]", "frames[0]: missing \"pred\""},
        BadCase{"joint count",
                "[{\"gt\": [{\"joints_mm\": " + joints(15) + "}], \"pred\": [{\"joints_mm\": " +
                    joints(14) + ", \"score\": 1, \"valid\": 0}]}]",
                "frames[0].pred[0].joints_mm: expected 15 joints like frames[0].gt[0].joints_mm, "
                "got 14"},
        BadCase{"point", "[{\"gt\": [{\"joints_mm\": [[1, 2]]}], \"pred\": []}]",
                "frames[0].gt[0].joints_mm[0]: expected [x, y, z]"},
        BadCase{"number", "[{\"gt\": [{\"joints_mm\": [[1, \"a\", 3]]}], \"pred\": []}]",
                "frames[0].gt[0].joints_mm[0][1]: expected a number"},
        BadCase{"vis length",
                "[{\"gt\": [{\"joints_mm\": " + joints(3) + ", \"vis\": [1, 1]}], \"pred\": []}]",
                "frames[0].gt[0].vis: expected 3 visibility flags"},
        BadCase{"no valid",
                "[{\"gt\": [], \"pred\": [{\"joints_mm\": " + joints(15) + ", \"score\": 1}]}]",
                "frames[0].pred[0]: has no \"valid\" flag"},
        BadCase{"no score",
                "[{\"gt\": [{\"joints_mm\": " + joints(15) +
                    "}], \"pred\": [{\"joints_mm\": " + joints(15) + ", \"valid\": 0}]}]",
                "frames[0].pred[0]: has no \"score\""},
        BadCase{"shelf joints",
                "[{\"gt\": [{\"actor\": 0, \"joints_mm\": " + joints(15) + "}], \"pred\": []}]",
                "shelf-style PCP needs the 14 Shelf joints"},
        BadCase{"format", "{\"format\": \"coco\", \"frames\": []}",
                "format: unknown evaluation format"},
        BadCase{"unknown key", "{\"frame\": [], \"frames\": []}", "frame: unknown key"},
        BadCase{"joint scores length",
                "[{\"gt\": [], \"pred\": [{\"joints_mm\": " + joints(3) +
                    ", \"score\": 1, \"valid\": 0, \"joint_scores\": [1, 1]}]}]",
                "frames[0].pred[0].joint_scores: expected 3 joint scores"},
        BadCase{"joint score range",
                "[{\"gt\": [], \"pred\": [{\"joints_mm\": " + joints(2) +
                    ", \"score\": 1, \"valid\": 0, \"joint_scores\": [1, 1.5]}]}]",
                "frames[0].pred[0].joint_scores[1]: a joint score is 0..1, got 1.5"},
        BadCase{"appearance length",
                "[{\"gt\": [], \"pred\": [{\"joints_mm\": " + joints(2) +
                    ", \"score\": 1, \"valid\": 0, \"appearance\": [0.5, 0.5]}]}]",
                "frames[0].pred[0].appearance: expected 3 colour values per bone"},
        BadCase{"appearance range",
                "[{\"gt\": [], \"pred\": [{\"joints_mm\": " + joints(2) +
                    ", \"score\": 1, \"valid\": 0, \"appearance\": [0.5, 2, 0.5]}]}]",
                "frames[0].pred[0].appearance[1]: a colour value is 0..1"},
        BadCase{"appearance type",
                "[{\"gt\": [], \"pred\": [{\"joints_mm\": " + joints(2) +
                    ", \"score\": 1, \"valid\": 0, \"appearance\": [0.5, \"x\", 0.5]}]}]",
                "frames[0].pred[0].appearance[1]"},
        BadCase{"stamp",
                "[{\"gt\": [], \"stamp_ns\": -3, \"pred\": [{\"joints_mm\": " + joints(2) +
                    ", \"score\": 1, \"valid\": 0}]}]",
                "frames[0].stamp_ns: expected a capture time in nanoseconds"}),
    [](const ::testing::TestParamInfo<BadCase>& info) {
      std::string n = info.param.name;
      for (char& ch : n) {
        if (!isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return n;
    });

// Catches a missing file reported without its name.
TEST(Input, MissingFileIsNamed) {
  auto r = ev::load_eval_input("/nonexistent/preds.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/nonexistent/preds.json"), std::string::npos);
}
