// The demo's tracking goal, end to end: `mvpd --config config/examples/demo.yaml`
// (five synthetic cameras filming three walking people, the demo model on the CPU, tracking as
// the demo rig configures it) and `mvpctl echo --json --count 60`, in scripts/test.sh's private
// network namespace. Real processes, real DDS, the shipped rig unchanged.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mvpd_test/child.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/slowdown.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// Catches the published stream not being a tracked one: untracked persons (id 0), duplicates
// (the raw model gives 5-6 per frame with ids 0), lost people, and ids churning (with the
// stage-2 model the tracker's defaults gave ~2.5 per frame with ~17 ids). The goals are
// every id >= 1, 3.0 +- 0.3 persons per frame over 60 frames and at most 5 distinct ids; the demo
// model does not hold the middle one on every stretch of the scene (see the bounds).
TEST(DemoTracking, OnePersonPerSyntheticPerson) {
  mvpd_test::TempDir dir;
  const std::string rig = (fs::path(MVPD_SOURCE_DIR) / "config/examples/demo.yaml").string();
  mvpd_test::Child daemon({MVPD_PATH, "--config", rig}, dir.file("mvpd"));
  auto echo = mvpd_test::run({MVPCTL_PATH, "echo", "--json", "--count", "60", "--timeout", "240"});
  ASSERT_EQ(echo.exit_code, 0) << echo.err << "\nmvpd:\n" << daemon.err();
  std::istringstream lines(echo.out);
  std::string line;
  int frames = 0;
  long persons = 0;
  std::set<std::uint32_t> ids;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    const nlohmann::json f = nlohmann::json::parse(line);
    ++frames;
    for (const auto& p : f["persons"]) {
      const auto id = p["id"].get<std::uint32_t>();
      EXPECT_GE(id, 1u) << "an untracked person in frame " << f["seq"];
      ids.insert(id);
      ++persons;
    }
  }
  ASSERT_EQ(frames, 60);
  const double mean = static_cast<double>(persons) / frames;
  std::printf("demo tracking: %.3f persons per frame over %d frames, %zu distinct ids\n", mean,
              frames, ids.size());
  // The daemon's synthetic cameras follow the real clock, so each run sees another 6 s of the
  // scene, and on some the demo model misses a person for seconds. With the stage-3 demo model,
  // `mvpctl predict --first-frame K --frame-stride 1 --frames 60` over 8 stretches, each with a
  // fresh tracker, gave 2.78-3.18 persons per frame and 3-4 distinct ids, and 11 runs of this
  // test 2.55-2.95 and 3 ids (2026-12-22, docs/performance.md). The bounds are that range with
  // a margin, not the goal's 2.7-3.3, which 2 of the 11 runs missed: a run outside them is a
  // tracker fault, not a stretch the model finds hard. With the stage-7 model and the section
  // of 2026-12-24: 8 stretches 2.77-2.95, 10 runs 2.58-2.95 with 3 ids (the daemon at 10 sets/s);
  // with the output filter and 1.5 s coasting, 8 stretches 2.77-2.95, 6 runs 2.73-2.95, 3 ids;
  // with the appearance cue, 8 stretches 2.77-3.05 (3-4 ids), 8 runs 2.60-2.95, 3 ids (4 runs
  // without it in the same hour: 2.55-2.95), under four busy loops 2.78 and 2.80 with 3 and 4.
  // A sanitizer tree infers one set in 2-3 s, so its 60 frames are 2.5 minutes of the scene
  // with 2-3 s between them: every miss of the model then outlasts coast_s, and more ids and
  // fewer persons are right there (TSan, stage-2 model: 6 ids). Such a tree checks the wide
  // bounds the stage-2 model's stretches needed (2.40-3.77 measured; 2.0-4.2) and not the ids.
  if (mvpd_test::kSlowdown == 1) {
    EXPECT_LE(mean, 3.5);
    EXPECT_GE(mean, 2.3);
    EXPECT_LE(ids.size(), 5u);
  } else {
    EXPECT_LE(mean, 4.2);
    EXPECT_GE(mean, 2.0);
    std::printf("demo tracking: id bound not checked in a sanitizer tree (%zu ids)\n", ids.size());
  }
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(10s * mvpd_test::kSlowdown);
  ASSERT_TRUE(code.has_value()) << "mvpd did not stop after SIGTERM";
  EXPECT_EQ(*code, 0) << daemon.err();
}

}  // namespace
