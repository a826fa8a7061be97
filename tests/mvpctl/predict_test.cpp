// `mvpctl predict` end to end on the tiny training model (tests/training/data): the frames file
// it writes carries the exact ground truth of the synthetic scene or of the recording, the
// predictions of the daemon's pipeline with their scores (--no-tracking: the raw network
// output; by default the tracker's persons with ids), and `mvpctl eval` reads it as it is.
// Bad input exits 2 naming the file or flag.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include "mvpd/capture/recording.hpp"
#include "mvpd/capture/synthetic.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd_test/process.hpp"
#include "samples.hpp"  // mvpctl/: compiled into this test

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kData = std::string(MVPD_SOURCE_DIR) + "/tests/training/data";
const std::string kRig = kData + "/tiny-rig.yaml";  // 2 synthetic cameras, 1 person, seed 3, 30 fps
// 2 views, 3 person queries; no DECODER.inference_conf_thr: the official default 0.1 applies.
const std::string kModel = kData + "/tiny-model.yaml";
// A tracking option line for the untrained tiny model (see Predict::tracked_rig()).
const std::string kUntrained = "  joint_confidence_threshold: 0.0\n";

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

mvpd_test::RunResult mvpctl(std::vector<std::string> args) {
  args.insert(args.begin(), MVPCTL_PATH);
  return mvpd_test::run(args);
}

class Predict : public ::testing::Test {
 protected:
  // A seeded tiny checkpoint, made on first use (RecordingSamples' test needs none).
  const std::string& checkpoint() {
    if (checkpoint_.empty()) {
      checkpoint_ = tmp_.file("tiny.pth");
      const auto r =
          mvpctl({"model", "init", "--model-config", kModel, "--seed", "5", "-o", checkpoint_});
      EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    return checkpoint_;
  }

  std::vector<std::string> base(const std::string& out) {
    return {"predict",    "--model-config", kModel, "--checkpoint",
            checkpoint(), "--threads",      "1",    "-o",
            out};
  }

  static std::vector<std::string> plus(std::vector<std::string> a,
                                       const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  }

  // The tiny rig with a tracking section the untrained tiny model can be tracked with: it starts
  // at the authors' focal prior, every joint score about 0.01, below the default joint threshold
  // (the tracker would see no joint and confirm nothing).
  const std::string& tracked_rig() {
    if (tracked_rig_.empty())
      tracked_rig_ = tmp_.write("tracked-rig.yaml", slurp(kRig) + "\ntracking:\n" + kUntrained);
    return tracked_rig_;
  }

  // Records `frames` sets of the tiny synthetic rig (lossless PNG) into DIR.
  std::string record(const std::string& name, int frames, const std::string& rig = kRig) const {
    const std::string dir = tmp_.file(name);
    const auto r =
        mvpctl({"record", "--config", rig, "--out", dir, "--frames", std::to_string(frames)});
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return dir;
  }

  mvpd_test::TempDir tmp_;
  std::string checkpoint_;
  std::string tracked_rig_;
};

void expect_same_joints(const json& joints, const mvpd::capture::PersonPose& pose,
                        const std::string& where) {
  ASSERT_EQ(joints.size(), 15u) << where;
  for (int j = 0; j < 15; ++j)
    for (int a = 0; a < 3; ++a)
      ASSERT_EQ(joints[j][a].get<double>(), pose.joints[j][a])
          << where << " joint " << j << " axis " << a;
}

// Every prediction row is what `mvpctl eval --sweep` needs: 15 joints, a score above the
// threshold it was written with, valid 0.
void expect_prediction_rows(const json& frames, double threshold) {
  for (const auto& f : frames) {
    for (const auto& p : f.at("pred")) {
      ASSERT_EQ(p.at("joints_mm").size(), 15u);
      EXPECT_GT(p.at("score").get<double>(), threshold);
      EXPECT_EQ(p.at("valid").get<int>(), 0);
    }
  }
}

// Catches: GT taken from the wrong scene frame (stride or seed ignored, off by one), GT rounded
// or in the wrong unit, frames missing, predictions dropped below a threshold that should keep
// them all (--threshold 0: every query has score > 0), a file that `mvpctl eval` rejects without
// extra flags, --threshold not filtering, and the model config's default threshold not applied.
TEST_F(Predict, SyntheticWritesSceneGroundTruthAndEvalAcceptsIt) {
  const std::string out = tmp_.file("frames.json");
  const auto r = mvpctl(plus(base(out), {"--config", kRig, "--frames", "3", "--frame-stride", "5",
                                         "--threshold", "0", "--no-tracking"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("3/3 samples"), std::string::npos) << r.err;  // progress on stderr
  for (const auto& e : fs::directory_iterator(tmp_.path()))          // the temporary was renamed
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
  const json doc = json::parse(slurp(out));
  EXPECT_EQ(doc.at("format"), "panoptic");
  const json& frames = doc.at("frames");
  ASSERT_EQ(frames.size(), 3u);
  // The same scene the rig's synthetic cameras render (tiny-rig.yaml: 1 person, seed 3, 30 fps).
  const mvpd::capture::SyntheticScene scene(1, 3, 30.0);
  for (int i = 0; i < 3; ++i) {
    const json& f = frames[i];
    EXPECT_EQ(f.at("frame").get<int>(), i);
    std::vector<mvpd::capture::PersonPose> poses;
    scene.poses(i * 5, poses);
    ASSERT_EQ(f.at("gt").size(), poses.size());
    for (std::size_t k = 0; k < poses.size(); ++k) {
      expect_same_joints(f.at("gt")[k].at("joints_mm"), poses[k], "frame " + std::to_string(i));
      EXPECT_EQ(f.at("gt")[k].at("vis"), json(std::vector<int>(15, 1)));
    }
    EXPECT_EQ(f.at("pred").size(), 3u);  // num_instance 3, all scores > 0
  }
  expect_prediction_rows(frames, 0.0);

  const auto e = mvpctl({"eval", out});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("Panoptic-style evaluation: 3 frames, 3 GT persons, 9 kept predictions"),
            std::string::npos)
      << e.out;
  EXPECT_NE(e.out.find("MPJPE(mm)"), std::string::npos) << e.out;
  const auto sweep = mvpctl({"eval", out, "--sweep", "0.1,0.5"});
  EXPECT_EQ(sweep.exit_code, 0) << sweep.err;

  // --threshold keeps exactly the rows above it, with the same scores and joints per query.
  const json first = frames[0].at("pred");
  const double median = [&] {
    std::vector<double> s;
    for (const auto& p : first) s.push_back(p.at("score").get<double>());
    std::sort(s.begin(), s.end());
    return s[1];
  }();
  char median_text[64];
  std::snprintf(median_text, sizeof(median_text), "%.17g", median);  // exactly the score
  const std::string out2 = tmp_.file("frames-thr.json");
  const auto r2 = mvpctl(plus(base(out2), {"--config", kRig, "--frames", "1", "--frame-stride", "5",
                                           "--threshold", median_text, "--no-tracking"}));
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const json kept = json::parse(slurp(out2)).at("frames")[0].at("pred");
  std::size_t above = 0;
  for (const auto& p : first) above += p.at("score").get<double>() > median;
  EXPECT_EQ(kept.size(), above);
  EXPECT_LT(kept.size(), first.size());  // the median row itself is not above the median
  for (const auto& p : kept) {
    bool found = false;
    for (const auto& q : first)
      if (q.at("query") == p.at("query")) {
        found = true;
        EXPECT_EQ(q.at("score"), p.at("score"));
        EXPECT_EQ(q.at("joints_mm"), p.at("joints_mm"));
      }
    EXPECT_TRUE(found);
  }

  // Without --threshold: DECODER.inference_conf_thr[0] (0.1, the official default), as
  // `mvpctl infer` uses it.
  const std::string out3 = tmp_.file("frames-default.json");
  const auto r3 = mvpctl(plus(
      base(out3), {"--config", kRig, "--frames", "3", "--frame-stride", "5", "--no-tracking"}));
  ASSERT_EQ(r3.exit_code, 0) << r3.err;
  const json frames3 = json::parse(slurp(out3)).at("frames");
  ASSERT_EQ(frames3.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    json expected = json::array();
    for (const auto& p : frames[i].at("pred"))
      if (p.at("score").get<double>() > 0.1) expected.push_back(p);
    EXPECT_EQ(frames3[i].at("pred"), expected) << "frame " << i;
    EXPECT_EQ(frames3[i].at("gt"), frames[i].at("gt"));
  }
}

// Catches: --scene-seed or --random-scenes ignored (the held-out set would be the training set),
// or random scenes without their 1..P people.
TEST_F(Predict, RandomScenesFollowTheSceneSeed) {
  auto gt_of = [&](const std::string& seed) {
    const std::string out = tmp_.file("random-" + seed + ".json");
    const auto r = mvpctl(plus(base(out), {"--config", kRig, "--frames", "2", "--random-scenes",
                                           "3", "--scene-seed", seed, "--threshold", "0.99"}));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    json gt = json::array();
    const json doc = json::parse(slurp(out));
    for (const auto& f : doc.at("frames")) {
      EXPECT_GE(f.at("gt").size(), 1u);
      EXPECT_LE(f.at("gt").size(), 3u);
      gt.push_back(f.at("gt"));
    }
    return gt;
  };
  const json a = gt_of("1000");
  EXPECT_EQ(a, gt_of("1000"));
  EXPECT_NE(a, gt_of("1001"));
}

// Catches --first-frame ignored or applied once per stride (a daemon's stretch of the wall-clock
// scene could not be replayed): samples of --first-frame 14 --frame-stride 7 are samples 2, 3
// of the run from frame 0, ground truth and raw predictions alike.
TEST_F(Predict, FirstFrameStartsTheSequenceThere) {
  auto frames_of = [&](const std::string& name, std::vector<std::string> extra) {
    const std::string out = tmp_.file(name + ".json");
    const auto r = mvpctl(plus(base(out), plus({"--config", kRig, "--frame-stride", "7",
                                                "--no-tracking", "--threshold", "0"},
                                               extra)));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(slurp(out)).at("frames");
  };
  const json all = frames_of("from0", {"--frames", "4"});
  const json later = frames_of("from14", {"--frames", "2", "--first-frame", "14"});
  ASSERT_EQ(all.size(), 4u);
  ASSERT_EQ(later.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(later[i].at("gt"), all[i + 2].at("gt")) << i;
    EXPECT_EQ(later[i].at("pred"), all[i + 2].at("pred")) << i;
  }
  EXPECT_NE(later[0].at("gt"), all[0].at("gt"));
}

// Catches: GT of each recorded set not carried through (or shifted by a set), the recording's
// rig.yaml not used as its calibration, predictions on the recording differing from those on the
// same scene frames rendered directly (same pixels, same pipeline), and --config not usable as
// the calibration of a recording.
TEST_F(Predict, RecordingCarriesItsGroundTruthAndFrames) {
  const std::string dir = record("take", 4);
  auto rec = mvpd::capture::Recording::open(dir);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  const auto& sets = rec->sets();
  ASSERT_EQ(sets.size(), 4u);

  const std::string out = tmp_.file("rec.json");
  const auto r = mvpctl(plus(base(out), {"--recording", dir, "--threshold", "0", "--no-tracking"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json frames = json::parse(slurp(out)).at("frames");
  ASSERT_EQ(frames.size(), 4u);
  const mvpd::capture::SyntheticScene scene(1, 3, 30.0);
  std::int64_t last_seq = 0;
  for (std::size_t s = 0; s < 4; ++s) {
    const json& f = frames[s];
    EXPECT_EQ(f.at("frame").get<std::size_t>(), s);
    ASSERT_EQ(f.at("gt").size(), sets[s].ground_truth.size());
    ASSERT_EQ(f.at("gt").size(), 1u);
    expect_same_joints(f.at("gt")[0].at("joints_mm"), sets[s].ground_truth[0],
                       "set " + std::to_string(s));
    // Independently of the recorder: a synthetic frame's seq is its scene frame.
    std::vector<mvpd::capture::PersonPose> poses;
    const auto seq = static_cast<std::int64_t>(sets[s].frames[0].seq);
    scene.poses(seq, poses);
    expect_same_joints(f.at("gt")[0].at("joints_mm"), poses[0],
                       "scene frame of set " + std::to_string(s));
    last_seq = std::max(last_seq, seq);
  }
  expect_prediction_rows(frames, 0.0);

  // The same scene frames rendered directly (stride 1: sample i = scene frame i).
  const std::string direct = tmp_.file("direct.json");
  const auto d = mvpctl(
      plus(base(direct), {"--config", kRig, "--frame-stride", "1", "--frames",
                          std::to_string(last_seq + 1), "--threshold", "0", "--no-tracking"}));
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const json direct_frames = json::parse(slurp(direct)).at("frames");
  for (std::size_t s = 0; s < 4; ++s) {
    const auto seq = static_cast<std::size_t>(sets[s].frames[0].seq);
    EXPECT_EQ(frames[s].at("pred"), direct_frames[seq].at("pred")) << "set " << s;
  }

  const auto e = mvpctl({"eval", out});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("Panoptic-style evaluation: 4 frames, 4 GT persons"), std::string::npos)
      << e.out;

  // The calibration from --config instead of the recording's rig.yaml; --frames takes the first.
  const std::string out2 = tmp_.file("rec2.json");
  const auto r2 = mvpctl(plus(base(out2), {"--recording", dir, "--config", kRig, "--frames", "2",
                                           "--threshold", "0", "--no-tracking"}));
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const json frames2 = json::parse(slurp(out2)).at("frames");
  ASSERT_EQ(frames2.size(), 2u);
  EXPECT_EQ(frames2[1], frames[1]);
}

// Every prediction of a tracked file: an id >= 1 once per frame, a published state, the pose and
// the score of a kept row. Returns, per id, the (frame position, age_s) pairs it appeared with.
std::map<std::uint32_t, std::vector<std::pair<std::size_t, double>>> expect_tracked_rows(
    const json& frames) {
  std::map<std::uint32_t, std::vector<std::pair<std::size_t, double>>> ages;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::vector<std::uint32_t> ids;
    for (const auto& p : frames[k].at("pred")) {
      const auto id = p.at("id").get<std::uint32_t>();
      EXPECT_GE(id, 1u) << "frame " << k;
      EXPECT_EQ(std::count(ids.begin(), ids.end(), id), 0) << "id " << id << " twice";
      ids.push_back(id);
      const std::string state = p.at("state");
      EXPECT_TRUE(state == "confirmed" || state == "coasting") << state;
      EXPECT_EQ(p.at("joints_mm").size(), 15u);
      EXPECT_EQ(p.at("valid").get<int>(), 0);
      EXPECT_GE(p.at("score").get<double>(), 0.0);
      ages[id].push_back({k, p.at("age_s").get<double>()});
    }
  }
  return ages;
}

void expect_no_ids(const json& frames, const std::string& what) {
  for (const auto& f : frames)
    for (const auto& p : f.at("pred")) EXPECT_FALSE(p.contains("id")) << what;
}

// Catches: predict not tracking by default (no ids, the eval --tracking input refused), ids
// below 1 or twice in a frame, the tracker fed with the sample index instead of the scene's clock
// (frame * stride / fps: a track's age must grow by 2/30 s per sample at stride 2 and 30 fps),
// --no-tracking writing ids, --raw-output differing from --no-tracking on the same forward
// passes, GT without "id", runs that are not reproducible (ids restart at 1), and the files not
// accepted by `mvpctl eval --tracking` resp. `--tracking --raw-predictions`.
TEST_F(Predict, TracksByDefaultOnTheScenesClock) {
  const std::string tracked = tmp_.file("tracked.json"), raw = tmp_.file("raw.json"),
                    untracked = tmp_.file("untracked.json"), again = tmp_.file("again.json");
  const std::vector<std::string> seq = {"--config",       tracked_rig(), "--frames",    "10",
                                        "--frame-stride", "2",           "--threshold", "0"};
  auto r = mvpctl(plus(plus(base(tracked), seq), {"--raw-output", raw}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tracked persons"), std::string::npos) << r.out;
  r = mvpctl(plus(plus(base(untracked), seq), {"--no-tracking"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = mvpctl(plus(base(again), seq));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const json t = json::parse(slurp(tracked)).at("frames");
  const json w = json::parse(slurp(raw)).at("frames");
  const json u = json::parse(slurp(untracked)).at("frames");
  ASSERT_EQ(t.size(), 10u);
  EXPECT_EQ(w, u);  // the raw output of the same forward passes
  EXPECT_EQ(json::parse(slurp(again)).at("frames"), t);
  expect_no_ids(u, "--no-tracking");
  expect_prediction_rows(u, 0.0);
  for (std::size_t k = 0; k < t.size(); ++k) {
    EXPECT_EQ(t[k].at("gt"), u[k].at("gt"));
    ASSERT_EQ(t[k].at("gt").size(), 1u);
    EXPECT_EQ(t[k].at("gt")[0].at("id").get<int>(), 0);  // the synthetic person's index
  }
  const auto ages = expect_tracked_rows(t);
  ASSERT_FALSE(ages.empty()) << "no track was confirmed in 10 frame sets";
  EXPECT_EQ(ages.begin()->first, 1u);  // ids start at 1
  EXPECT_FALSE(t.back().at("pred").empty());
  for (const auto& [id, seen] : ages) {
    for (const auto& [k, age] : seen) {
      const double expected =
          seen.front().second + static_cast<double>(k - seen.front().first) * 2.0 / 30.0;
      EXPECT_NEAR(age, expected, 1e-9) << "id " << id << " frame " << k;
    }
  }

  const std::string metrics = tmp_.file("tracking.json");
  auto e = mvpctl({"eval", "--tracking", tracked, "--json", metrics});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const json m = json::parse(slurp(metrics)).at("metrics");
  EXPECT_EQ(m.at("predictions"), "tracked");
  EXPECT_EQ(m.at("frames").get<int>(), 10);
  EXPECT_EQ(m.at("gt_tracks").get<int>(), 1);
  EXPECT_EQ(m.at("pred_tracks").get<std::size_t>(), ages.size());
  e = mvpctl({"eval", "--tracking", "--raw-predictions", untracked, "--json", metrics});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(json::parse(slurp(metrics)).at("metrics").at("predictions"), "untracked");
  e = mvpctl({"eval", "--tracking", untracked});
  EXPECT_EQ(e.exit_code, 2) << e.err;  // no ids: not a tracked stream
}

// Catches `mvpctl track` replaying anything but the tracker predict ran (the rig's options, the
// kept rows, their joint scores and appearance descriptors, the frames' capture times): on
// predict's --raw-output it must give predict's tracked file exactly ("row" naming the raw row
// predict's "query" came from); frames without "stamp_ns" refused unless --fps times them;
// --threshold not filtering; joint scores ignored (all 0: no joint is usable, so no track); a rig
// without tracking accepted.
TEST_F(Predict, TrackReplaysPredictsTracker) {
  // With the appearance cue, so that the descriptors predict writes are what it tracked with.
  const std::string eager = tmp_.write("eager-track.yaml", slurp(kRig) + R"(
tracking:
  confirm_hits: 1
  confirm_window: 1
  appearance: {enabled: true}
)" + kUntrained);
  const std::string off =
      tmp_.write("off-track.yaml", slurp(kRig) + "\ntracking: {enabled: false}\n");
  const std::string tracked = tmp_.file("t.json"), raw = tmp_.file("r.json"),
                    replay = tmp_.file("replay.json");
  auto r = mvpctl(plus(base(tracked), {"--config", eager, "--frames", "8", "--frame-stride", "2",
                                       "--threshold", "0", "--raw-output", raw}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = mvpctl({"track", raw, "--config", eager, "-o", replay});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tracked persons"), std::string::npos) << r.out;
  const json t = json::parse(slurp(tracked)).at("frames");
  const json w = json::parse(slurp(raw)).at("frames");
  const json p = json::parse(slurp(replay)).at("frames");
  ASSERT_EQ(p.size(), t.size());
  std::size_t rows = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    EXPECT_EQ(t[k].at("stamp_ns").get<std::int64_t>(),
              std::llround(static_cast<double>(k) * 2.0 * 1e9 / 30.0));
    EXPECT_EQ(p[k].at("stamp_ns"), t[k].at("stamp_ns"));
    EXPECT_EQ(p[k].at("gt"), t[k].at("gt"));
    ASSERT_EQ(p[k].at("pred").size(), t[k].at("pred").size()) << "frame " << k;
    for (std::size_t i = 0; i < t[k].at("pred").size(); ++i) {
      json a = t[k].at("pred")[i], b = p[k].at("pred")[i];
      const int query = a.at("query"), row = b.at("row");
      if (query < 0) {
        EXPECT_EQ(row, -1);
      } else {
        ASSERT_GE(row, 0);
        EXPECT_EQ(w[k].at("pred").at(static_cast<std::size_t>(row)).at("query").get<int>(), query);
      }
      a.erase("query");
      b.erase("row");
      EXPECT_EQ(a, b) << "frame " << k << " track " << i;
      ++rows;
    }
  }
  EXPECT_GT(rows, 0u) << "confirm_hits 1 published nothing";
  EXPECT_EQ(mvpctl({"eval", "--tracking", replay}).exit_code, 0);
  // Every raw row carries its descriptor: 3 values per bone of the skeleton, a number 0..1 or
  // null (unseen).
  std::size_t described = 0;
  for (const auto& f : w) {
    for (const auto& q : f.at("pred")) {
      ASSERT_EQ(q.at("appearance").size(), 42u);
      for (const auto& v : q.at("appearance")) {
        if (v.is_null()) continue;
        EXPECT_GE(v.get<double>(), 0.0);
        EXPECT_LE(v.get<double>(), 1.0);
        ++described;
      }
    }
  }
  EXPECT_GT(described, 0u) << "no bone of any row was seen";

  // Without stamps: refused, then timed by --fps (frame k of stride 2 at 30 fps is k / 15 s).
  json unstamped = json::parse(slurp(raw));
  for (auto& f : unstamped.at("frames")) f.erase("stamp_ns");
  const std::string bare = tmp_.write("bare.json", unstamped.dump());
  r = mvpctl({"track", bare, "--config", eager, "-o", tmp_.file("x.json")});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bare.json: frames[0] has no \"stamp_ns\""), std::string::npos) << r.err;
  r = mvpctl({"track", bare, "--config", eager, "--fps", "0", "-o", tmp_.file("x.json")});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--fps must be positive"), std::string::npos) << r.err;
  r = mvpctl({"track", bare, "--config", eager, "--fps", "15", "-o", tmp_.file("fps.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(slurp(tmp_.file("fps.json"))).at("frames"), p);

  auto published = [&](const std::string& file) {
    std::size_t n = 0;
    for (const auto& f : json::parse(slurp(file)).at("frames")) n += f.at("pred").size();
    return n;
  };
  r = mvpctl({"track", raw, "--config", eager, "--threshold", "1", "-o", tmp_.file("none.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(published(tmp_.file("none.json")), 0u);
  json blind = json::parse(slurp(raw));
  for (auto& f : blind.at("frames"))
    for (auto& q : f.at("pred")) q["joint_scores"] = std::vector<double>(15, 0.0);
  r = mvpctl({"track", tmp_.write("blind.json", blind.dump()), "--config", eager, "-o",
              tmp_.file("blind-out.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(published(tmp_.file("blind-out.json")), 0u);

  r = mvpctl({"track", raw, "--config", eager, "--threshold", "-0.5", "-o", tmp_.file("neg.json")});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--threshold must be a score 0..1"), std::string::npos) << r.err;
  r = mvpctl({"track", raw, "--config", off, "-o", tmp_.file("off.json")});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("tracking.enabled is false"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp_.file("off.json")));
}

// Catches the tracker fed with anything but the recording's own capture times (a track's age
// must grow as the recorded timestamps do), and a recording's GT without its ids.
TEST_F(Predict, TracksARecordingOnItsTimestamps) {
  const std::string dir = record("tracked-take", 8, tracked_rig());
  auto rec = mvpd::capture::Recording::open(dir);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  const std::string out = tmp_.file("rec-tracked.json");
  const auto r = mvpctl(plus(base(out), {"--recording", dir, "--threshold", "0"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json frames = json::parse(slurp(out)).at("frames");
  ASSERT_EQ(frames.size(), 8u);
  for (std::size_t k = 0; k < frames.size(); ++k)
    EXPECT_EQ(frames[k].at("gt")[0].at("id").get<int>(), rec->sets()[k].ground_truth[0].id);
  const auto ages = expect_tracked_rows(frames);
  ASSERT_FALSE(ages.empty()) << "no track was confirmed in 8 frame sets";
  for (const auto& [id, seen] : ages) {
    const std::int64_t t0 = rec->sets()[seen.front().first].timestamp_ns;
    for (const auto& [k, age] : seen)
      EXPECT_NEAR(age - seen.front().second,
                  static_cast<double>(rec->sets()[k].timestamp_ns - t0) / 1e9, 1e-6)
          << "id " << id << " set " << k;
  }
  EXPECT_EQ(mvpctl({"eval", "--tracking", out}).exit_code, 0);
}

// Catches predict tracking with built-in options instead of the rig's `tracking:` section (what
// the daemon would publish with): confirm_hits 1 publishes a track from the first frame set,
// which the defaults (3 hits) never do, and `enabled: false` writes the raw rows, as mvpd would
// publish them, with --raw-output refused as a duplicate of -o.
TEST_F(Predict, FollowsTheRigsTrackingSection) {
  const std::string rig_text = slurp(kRig);
  const std::string eager = tmp_.write("eager.yaml", rig_text + R"(
tracking:
  confirm_hits: 1
  confirm_window: 1
)" + kUntrained);
  const std::string off = tmp_.write("off.yaml", rig_text + "\ntracking: {enabled: false}\n");
  const std::vector<std::string> seq = {"--frames", "3", "--frame-stride", "2", "--threshold", "0"};
  const std::string out = tmp_.file("eager.json"), defaults = tmp_.file("defaults.json"),
                    raw = tmp_.file("off.json"), none = tmp_.file("none.json");
  auto r = mvpctl(plus(plus(base(out), {"--config", eager}), seq));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = mvpctl(plus(plus(base(defaults), {"--config", kRig}), seq));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json e = json::parse(slurp(out)).at("frames");
  const json d = json::parse(slurp(defaults)).at("frames");
  expect_tracked_rows(e);
  EXPECT_FALSE(e[0].at("pred").empty());
  EXPECT_TRUE(d[0].at("pred").empty());

  r = mvpctl(plus(plus(base(raw), {"--config", off}), seq));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = mvpctl(plus(plus(base(none), {"--config", kRig, "--no-tracking"}), seq));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(slurp(raw)).at("frames"), json::parse(slurp(none)).at("frames"));
  expect_no_ids(json::parse(slurp(raw)).at("frames"), "tracking.enabled: false");
  r = mvpctl(plus(plus(base(raw), {"--config", off, "--raw-output", tmp_.file("x.json")}), seq));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("tracking.enabled: false"), std::string::npos) << r.err;
}

// Catches random scenes (a new scene per sample: no sequence) being tracked into meaningless
// ids, and --raw-output accepted where it would duplicate -o.
TEST_F(Predict, RandomScenesAndNoTrackingWriteNoIds) {
  const std::string out = tmp_.file("random.json"), raw = tmp_.file("random-raw.json");
  auto r = mvpctl(plus(
      base(out), {"--config", kRig, "--frames", "3", "--random-scenes", "2", "--threshold", "0"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_no_ids(json::parse(slurp(out)).at("frames"), "--random-scenes");
  r = mvpctl(plus(
      base(out), {"--config", kRig, "--frames", "3", "--random-scenes", "2", "--raw-output", raw}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--raw-output"), std::string::npos) << r.err;
  r = mvpctl(
      plus(base(out), {"--config", kRig, "--frames", "3", "--no-tracking", "--raw-output", raw}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(raw));
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// RecordingSamples on its own (the predictions of an untrained `model init` checkpoint hardly
// depend on the pixels, so the CLI test above cannot see a decoding fault). Catches: frames
// decoded wrongly (RGB/BGR swap, lossy decode, wrong size), views not in the calibration rig's
// order (cameras must be found by name), GT not that of its set, the modulo wrap training relies
// on, and a rig camera missing from the recording not reported.
TEST_F(Predict, RecordingSamplesDecodeTheRecordedPixels) {
  const std::string dir = record("take", 3);
  mvpd::Diagnostics diag;
  auto rig = mvpd::config::load_rig_config(kRig, diag);
  ASSERT_TRUE(rig.ok()) << diag.format();
  auto rec = mvpd::capture::Recording::open(dir);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  auto samples = mvpd::cli::RecordingSamples::create(dir, *rig);
  ASSERT_TRUE(samples.ok()) << samples.error().message;
  ASSERT_EQ((*samples)->sets(), 3);
  ASSERT_EQ((*samples)->views(), 2);
  // The same scene rendered directly: sample k = scene frame k (stride 1, one scene).
  auto direct = mvpd::cli::SyntheticSamples::create(*rig, 1, 3, 1, 0);
  ASSERT_TRUE(direct.ok()) << direct.error().message;

  auto reversed_rig = *rig;
  std::reverse(reversed_rig.cameras.begin(), reversed_rig.cameras.end());
  auto reversed = mvpd::cli::RecordingSamples::create(dir, reversed_rig);
  ASSERT_TRUE(reversed.ok()) << reversed.error().message;

  for (std::int64_t s = 0; s < 3; ++s) {
    const auto seq =
        static_cast<std::int64_t>(rec->sets()[static_cast<std::size_t>(s)].frames[0].seq);
    auto got = (*samples)->sample(s);
    ASSERT_TRUE(got.ok()) << got.error().message;
    auto want = (*direct)->sample(seq);
    ASSERT_TRUE(want.ok()) << want.error().message;
    ASSERT_EQ(got->images.size(), 2u);
    for (std::size_t v = 0; v < 2; ++v)
      EXPECT_TRUE(same_pixels(got->images[v], want->images[v])) << "set " << s << " view " << v;
    EXPECT_EQ(got->persons_mm, want->persons_mm) << "set " << s;

    auto rev = (*reversed)->sample(s);
    ASSERT_TRUE(rev.ok()) << rev.error().message;
    EXPECT_TRUE(same_pixels(rev->images[0], want->images[1])) << "set " << s;
    EXPECT_TRUE(same_pixels(rev->images[1], want->images[0])) << "set " << s;

    auto wrapped = (*samples)->sample(s + 3);
    ASSERT_TRUE(wrapped.ok()) << wrapped.error().message;
    EXPECT_TRUE(same_pixels(wrapped->images[0], got->images[0])) << "set " << s;
    EXPECT_EQ(wrapped->persons_mm, got->persons_mm);
  }

  auto renamed = *rig;
  renamed.cameras[1].name = "cam9";
  auto missing = mvpd::cli::RecordingSamples::create(dir, renamed);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find(dir + ": the recording has no camera 'cam9'"),
            std::string::npos)
      << missing.error().message;
}

// Catches: bad input crashing, exiting 0 or 1, or failing without naming what is wrong.
TEST_F(Predict, BadInputExitsTwoNamingTheFile) {
  const std::string out = tmp_.file("bad.json");

  // A recording without ground truth (the index lines of a real recording, "gt" removed).
  const std::string dir = record("nogt", 2);
  {
    std::ifstream in(dir + "/index.jsonl");
    std::string line, text;
    while (std::getline(in, line)) {
      json j = json::parse(line);
      j.erase("gt");
      text += j.dump() + "\n";
    }
    in.close();
    std::ofstream(dir + "/index.jsonl", std::ios::trunc) << text;
  }
  auto r = mvpctl(plus(base(out), {"--recording", dir}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(dir + ": the recording carries no ground truth"), std::string::npos)
      << r.err;

  // A rig with a camera that is not synthetic, without --recording.
  std::string rig_text = slurp(kRig);
  const std::string synthetic = "{type: synthetic, persons: 1, seed: 3,";
  ASSERT_NE(rig_text.find(synthetic), std::string::npos);
  rig_text.replace(rig_text.find(synthetic), synthetic.size(), "{type: v4l2, device: /dev/video0,");
  const std::string v4l2 = tmp_.write("v4l2.yaml", rig_text);
  r = mvpctl(plus(base(out), {"--config", v4l2}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(v4l2), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("camera 'cam0' is not synthetic"), std::string::npos) << r.err;

  // A checkpoint that does not exist.
  const std::string missing = tmp_.file("missing.pth");
  r = mvpctl(
      {"predict", "--model-config", kModel, "--checkpoint", missing, "--config", kRig, "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;

  // A recording directory that does not exist.
  r = mvpctl(plus(base(out), {"--recording", tmp_.file("nowhere")}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(tmp_.file("nowhere")), std::string::npos) << r.err;

  // A model for another camera count (3 views) on the 2-camera rig.
  const std::string three = std::string(MVPD_SOURCE_DIR) + "/tests/service/data/tiny-3view.yaml";
  r = mvpctl({"predict", "--model-config", three, "--checkpoint", checkpoint(), "--config", kRig,
              "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("takes 3 views"), std::string::npos) << r.err;

  // A negative --first-frame, and one beside random scenes (they draw a frame per sample).
  r = mvpctl(plus(base(out), {"--config", kRig, "--first-frame", "-3"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--first-frame must be 0 or positive"), std::string::npos) << r.err;
  r = mvpctl(plus(base(out), {"--config", kRig, "--first-frame", "5", "--random-scenes", "2"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--first-frame: --random-scenes"), std::string::npos) << r.err;

  // Neither a rig nor a recording.
  r = mvpctl({"predict", "--model-config", kModel, "--checkpoint", checkpoint(), "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--recording"), std::string::npos) << r.err;

  EXPECT_FALSE(fs::exists(out));  // no failed run left a file behind
}

}  // namespace

// The committed demo model (config/examples/models/demo-r18-5view.pth, trained by
// scripts/train-demo-model.sh) on the demo's own scene: catches a demo checkpoint that no longer
// loads with its config, a retrained or converted model that lost its accuracy, and a demo whose
// skeletons do not follow the synthetic people (the README promises that they do). Bounds are
// loose against the figures in docs/performance.md so that only a real regression fails.
// Measured: MPJPE 194 mm, Recall@500 100 % on these 4 frames (docs/performance.md: 193 mm on
// 100 held-out frames). The model is far from the paper's accuracy (AP at <= 150 mm is ~0), so
// only MPJPE and recall are bounded.
constexpr double kDemoMaxMpjpeMm = 240;

TEST_F(Predict, DemoModelFollowsTheSyntheticPeople) {
  const std::string examples = std::string(MVPD_SOURCE_DIR) + "/config/examples";
  const std::string frames = tmp_.file("demo.frames.json");
  const std::string metrics = tmp_.file("demo.metrics.json");
  auto r = mvpctl({"predict", "--config", examples + "/synthetic-5cam.yaml", "--model-config",
                   examples + "/models/demo-r18-5view.yaml", "--checkpoint",
                   examples + "/models/demo-r18-5view.pth", "--persons", "3", "--scene-seed", "7",
                   "--frames", "4", "--frame-stride", "40", "--no-tracking", "-o", frames});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = mvpctl({"eval", frames, "--json", metrics});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json m = json::parse(slurp(metrics)).at("metrics");
  ASSERT_EQ(m.at("thresholds_mm").at(1).get<double>(), 50.0);
  ASSERT_FALSE(m.at("mpjpe_mm").is_null()) << r.out;
  EXPECT_LT(m.at("mpjpe_mm").get<double>(), kDemoMaxMpjpeMm) << r.out;
  EXPECT_GT(m.at("recall_500mm").get<double>(), 0.9) << r.out;

  // With every camera lost nothing is left to run on: refused with a sentence, not a guess.
  r = mvpctl({"predict", "--config", examples + "/synthetic-5cam.yaml", "--model-config",
              examples + "/models/demo-r18-5view.yaml", "--checkpoint",
              examples + "/models/demo-r18-5view.pth", "--frames", "1", "--blank-views",
              "cam0,cam1,cam2,cam3,cam4", "--no-tracking", "-o", frames});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("at least one view must remain"), std::string::npos) << r.err;
}

// mvpctl predict with the demo model on `rig` (of config/examples): the demo's scene (seed 7,
// 3 people), `frames` samples `stride` scene frames apart.
std::vector<std::string> demo_predict(const std::string& rig, const std::string& frames,
                                      const std::string& stride) {
  const std::string examples = std::string(MVPD_SOURCE_DIR) + "/config/examples";
  return {"predict",
          "--config",
          examples + "/" + rig,
          "--model-config",
          examples + "/models/demo-r18-5view.yaml",
          "--checkpoint",
          examples + "/models/demo-r18-5view.pth",
          "--persons",
          "3",
          "--scene-seed",
          "7",
          "--frames",
          frames,
          "--frame-stride",
          stride};
}

// The demo's steps after the network (--post all: heatmap refinement, duplicate suppression) on
// 12 frame sets of the demo's own scene: catches steps that are not wired through predict (all
// equal to none), a refinement that does not pull the joints onto the people, and a suppression
// that leaves the duplicates. Measured on these sets: none 137 mm, AP100 6 %, 113 rows above
// 0.1 for 36 people; all 69 mm, AP100 82 %, 60 rows (docs/performance.md: 117.0 and 56.9 mm on
// 100 held-out sets of 1-3 people). A rig without the section (synthetic-5cam.yaml) gives the
// network's poses by default.
TEST_F(Predict, DemoPostStepsPutTheJointsOnThePeople) {
  auto run = [&](const std::string& post) {
    const std::string frames = tmp_.file("post-" + post + ".frames.json");
    const std::string metrics = tmp_.file("post-" + post + ".metrics.json");
    auto args = demo_predict("synthetic-5cam.yaml", "12", "7");
    args.insert(args.end(), {"--no-tracking", "-o", frames});
    if (!post.empty()) args.insert(args.end(), {"--post", post});
    auto r = mvpctl(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = mvpctl({"eval", frames, "--json", metrics});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return std::make_pair(slurp(frames), json::parse(slurp(metrics)));
  };
  const auto [none_frames, none] = run("none");
  const auto [all_frames, all] = run("all");
  const auto [rig_frames, rig] = run("");
  EXPECT_EQ(rig_frames, none_frames) << "the rig has no steps after the network";
  const json& nm = none.at("metrics");
  const json& am = all.at("metrics");
  const double none_mpjpe = nm.at("mpjpe_mm").get<double>();
  const double all_mpjpe = am.at("mpjpe_mm").get<double>();
  EXPECT_LT(all_mpjpe, 90.0);
  EXPECT_LT(all_mpjpe, none_mpjpe - 40.0);
  // AP at 100 mm (thresholds 25, 50, ..., 150).
  EXPECT_LT(nm.at("ap").at(3).get<double>(), 0.3);
  EXPECT_GT(am.at("ap").at(3).get<double>(), 0.6);
  const double gt = none.at("breakdown").at("gt_persons").get<double>();
  ASSERT_EQ(gt, 36.0);
  EXPECT_GT(none.at("breakdown").at("kept_rows").get<double>(), 2.5 * gt);
  EXPECT_LE(all.at("breakdown").at("kept_rows").get<double>(), 2.0 * gt);
  EXPECT_GE(am.at("recall_500mm").get<double>(), 0.9);
}

// --blank-views: catches a lost camera that predict still feeds to the model as an image (an
// option that would measure nothing), one applied to the synthetic scene only, a list that
// leaves no view, and an unknown camera name accepted silently.
TEST_F(Predict, BlankViewsAreAbsentViews) {
  const std::string out = tmp_.file("blank.json");
  auto r = mvpctl({"predict", "--config", kRig, "--model-config", kModel, "--checkpoint",
                   checkpoint(), "--frames", "2", "--no-tracking", "--threshold", "0", "-o", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string all_views = slurp(out);
  r = mvpctl({"predict", "--config", kRig, "--model-config", kModel, "--checkpoint", checkpoint(),
              "--frames", "2", "--no-tracking", "--threshold", "0", "--blank-views", "cam1", "-o",
              out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(slurp(out), all_views) << "a lost camera changed nothing";
  r = mvpctl({"predict", "--config", kRig, "--model-config", kModel, "--checkpoint", checkpoint(),
              "--frames", "2", "--blank-views", "cam9", "-o", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cam9"), std::string::npos) << r.err;
}

// The demo model on 10 consecutive frame sets of the demo rig (10 fps, the demo's score threshold
// 0.25, the network's own rows: --post none, without the rig's duplicate suppression): catches
// a tracker that is not in predict's path or does not de-duplicate and smooth the real model's
// output (fewer persons per frame than the raw rows, lower jitter), and tracked
// and raw files that `mvpctl eval --tracking` cannot score. docs/performance.md has the 200-frame
// figures (at 0.25 with demo.yaml's tracking section: mean 2.97 tracked vs 6.06 raw persons per
// frame, jitter 56 vs 104 mm/frame^2).
TEST_F(Predict, DemoModelTrackedStreamIsDeduplicatedAndSmoother) {
  const std::string tracked = tmp_.file("demo-tracked.json"), raw = tmp_.file("demo-raw.json");
  auto args = demo_predict("demo.yaml", "10", "1");
  args.insert(args.end(),
              {"--threshold", "0.25", "--post", "none", "-o", tracked, "--raw-output", raw});
  auto r = mvpctl(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json t = json::parse(slurp(tracked)).at("frames");
  const json w = json::parse(slurp(raw)).at("frames");
  ASSERT_EQ(t.size(), 10u);
  expect_tracked_rows(t);
  std::size_t tracked_rows = 0, raw_rows = 0;
  // From frame set 4 on, after the tracks are confirmed (3 hits by default).
  for (std::size_t k = 4; k < t.size(); ++k) {
    tracked_rows += t[k].at("pred").size();
    raw_rows += w[k].at("pred").size();
  }
  EXPECT_GT(tracked_rows, 0u);
  EXPECT_LT(tracked_rows, raw_rows);
  auto jitter = [&](const std::vector<std::string>& args) {
    const std::string metrics = tmp_.file("demo-tracking.json");
    std::vector<std::string> a = {"eval", "--tracking"};
    a.insert(a.end(), args.begin(), args.end());
    a.insert(a.end(), {"--json", metrics});
    const auto e = mvpctl(a);
    EXPECT_EQ(e.exit_code, 0) << e.err;
    const json m = json::parse(slurp(metrics)).at("metrics");
    EXPECT_FALSE(m.at("jitter_mm_per_frame2").is_null()) << e.out;
    return m.at("jitter_mm_per_frame2").is_null() ? 0.0
                                                  : m.at("jitter_mm_per_frame2").get<double>();
  };
  const double tracked_jitter = jitter({tracked});
  const double raw_jitter = jitter({"--raw-predictions", raw});
  EXPECT_LT(tracked_jitter, raw_jitter);
}
