// The calibration on rigs no project file describes, as a new user records them: seeded random
// rigs (4-8 cameras, 3-5 m, unevenly spaced, each lens its own) and the four-corner studio, the
// 80 mm board of `mvpctl calib board`'s defaults, 300 frames of the synthetic take. Checks the
// take (every neighbouring pair shares views), the solved rig against the truth, the report's
// precision and weak links, and the implausible-fit checks.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "charuco_rig.hpp"
#include "mvpd/calibration/solve/compare.hpp"
#include "mvpd/calibration/solve/report.hpp"

namespace mvpd::calib {
namespace {

namespace fs = std::filesystem;

// `mvpctl calib board`'s default board: 7x5 squares of 80 mm, 60 mm 5x5 markers.
struct DefaultBoard {
  DefaultBoard() {
    dir = fs::temp_directory_path() / ("mvpd-unseen-test-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    path = (dir / "board.yaml").string();
    std::ofstream(path) << board_yaml(spec);
  }
  ~DefaultBoard() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  fs::path dir;
  std::string path;
  CharucoBoardSpec spec;  // the defaults
};

constexpr int kFrames = 300;

// The goals: centres <= 3 mm, rotations <= 0.1 degree, focal lengths <= 0.3 % of the truth
// after the best rigid alignment (measured on seeds 7001-7003 and the studio:
// docs/calibration.md).
void expect_goals(const mvpd_test::Agreement& a) {
  EXPECT_LE(a.centre_mm, 3.0);
  EXPECT_LE(a.rotation_deg, 0.1);
  EXPECT_LE(a.focal_rel, 0.003);
}

// Every pair of neighbours (the cameras are made in azimuth order) shares 20 views or more (23-54
// measured), and a pair under min_shared is named as a weak link when the spanning tree hangs on
// it.
void expect_neighbours_tied(const SolveResult& r) {
  const int n = static_cast<int>(r.report.cameras.size());
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const int shared =
        r.report.shared_frames[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    EXPECT_GE(shared, 20) << r.report.cameras[static_cast<std::size_t>(i)].name << "-"
                          << r.report.cameras[static_cast<std::size_t>(j)].name;
  }
  for (const auto& [p, c] : r.report.tree) {
    const bool weak =
        r.report.shared_frames[static_cast<std::size_t>(p)][static_cast<std::size_t>(c)] <
        r.report.min_shared;
    bool named = false;
    for (const WeakLink& w : r.report.weak_links) named = named || (w.parent == p && w.child == c);
    EXPECT_EQ(weak, named) << r.report.cameras[static_cast<std::size_t>(c)].name;
  }
  EXPECT_TRUE(r.report.excluded.empty())
      << (r.report.excluded.empty() ? "" : r.report.excluded.front().reason);
}

void print(const SolveResult& r, const mvpd_test::Agreement& a) {
  std::printf("%s", report_summary(r).c_str());
  std::printf("%s", agreement_summary(a.full).c_str());
  for (std::size_t i = 0; i < r.report.cameras.size(); ++i) {
    const auto& c = a.full.cameras[i];
    std::printf("%s: centre %.3f mm (expected sd %.3f), rotation %.4f deg (expected sd %.4f)\n",
                r.report.cameras[i].name.c_str(), c.centre_mm, r.report.cameras[i].sigma_centre_mm,
                c.rotation_deg, r.report.cameras[i].sigma_rotation_deg);
  }
}

// Catches a take or a solve tuned to the example rigs: a seeded family of random rigs (the seed
// draws the camera count, 4-8, and everything else) must meet the goals with every neighbouring
// pair tied by 20 views or more.
class UnseenRig : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(UnseenRig, MeetsTheAccuracyGoals) {
  DefaultBoard board;
  const std::uint64_t seed = GetParam();
  const int n = 4 + static_cast<int>((seed * 2654435761ULL >> 7) % 5);
  const auto truth = mvpd_test::random_rig(n, 3000, 5000, seed);
  std::printf("rig seed %llu: %d cameras\n", static_cast<unsigned long long>(seed), n);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, seed);
  auto views = mvpd_test::render_and_detect(rig, board.spec, kFrames);
  ASSERT_EQ(views.size(), truth.size());
  auto r = solve_rig(views, board.spec, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  print(r.value(), a);
  expect_goals(a);
  expect_neighbours_tied(r.value());
}

INSTANTIATE_TEST_SUITE_P(Seeds, UnseenRig, ::testing::Values(7001, 7002, 7003));

// Catches the room rig failing again (four cameras in the corners of a room, 90 degrees
// or more apart, ~4 m away: the take never tied them, a camera hung on one shared frame).
// (The 80 mm board lying on the floor in its middle is 4.6 m from each camera at 60 degrees: 9 px
// squares, below the detector; `board-on-floor` is checked on a closer rig by the CLI test.)
TEST(UnseenRigs, FourCornerStudio) {
  DefaultBoard board;
  const auto truth = mvpd_test::four_corner_studio(4242);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 4242);
  auto views = mvpd_test::render_and_detect(rig, board.spec, kFrames);
  ASSERT_EQ(views.size(), 4u);
  auto r = solve_rig(views, board.spec, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  print(r.value(), a);
  expect_goals(a);
  expect_neighbours_tied(r.value());
}

// Three cameras of a small rig, 120 frames (the cheaper cases below).
std::vector<CameraViews> small_take(const DefaultBoard& board, std::vector<Camera>& truth) {
  truth = mvpd_test::random_rig(3, 3000, 3500, 515);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 515);
  return mvpd_test::render_and_detect(rig, board.spec, 120);
}

// Catches a camera that hangs on a few shared views passing unnoticed (the 4-camera room rig once:
// one camera tied by a single frame, 10 mm and 0.33 degrees off, nothing said): cam2 keeps only 3
// of the views it shares with the others. The report must name it with what to record, and its
// expected precision must be worse than the well-tied cameras'.
TEST(UnseenRigs, WeakLinkIsNamedWithWhatToRecord) {
  DefaultBoard board;
  std::vector<Camera> truth;
  auto views = small_take(board, truth);
  ASSERT_EQ(views.size(), 3u);
  auto shared_with_others = [&](const BoardView& v) {
    for (int c = 0; c < 2; ++c)
      for (const BoardView& o : views[static_cast<std::size_t>(c)].views)
        if (o.frame == v.frame && o.ids.size() >= 8) return true;
    return false;
  };
  std::vector<BoardView> kept;
  int shared = 0;
  for (const BoardView& v : views[2].views) {
    if (!shared_with_others(v)) {
      kept.push_back(v);
    } else if (shared < 3 && v.ids.size() >= 12) {
      kept.push_back(v);
      ++shared;
    }
  }
  ASSERT_EQ(shared, 3);
  views[2].views = kept;
  SolveOptions options;
  options.min_shared = 10;  // the other pairs of this short take share 15 or more
  auto r = solve_rig(views, board.spec, options);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& rep = r.value().report;
  std::printf("%s", report_summary(r.value()).c_str());
  ASSERT_EQ(rep.weak_links.size(), 1u);
  const WeakLink& w = rep.weak_links.front();
  EXPECT_EQ(w.child, 2);
  EXPECT_LE(w.shared, 3);
  const std::string other = rep.cameras[static_cast<std::size_t>(w.parent)].name;
  EXPECT_NE(w.sentence.find("camera 'cam2' is tied to the rig by only"), std::string::npos)
      << w.sentence;
  EXPECT_NE(w.sentence.find("hold the board where cam2 and " + other + " both see it"),
            std::string::npos)
      << w.sentence;
  EXPECT_NE(report_summary(r.value()).find("weak link: camera 'cam2'"), std::string::npos);
  const std::string json = report_json(r.value(), board.spec, "take");
  EXPECT_NE(json.find("\"weak_links\""), std::string::npos);
  EXPECT_NE(json.find("\"centre_sd_mm\""), std::string::npos);
  // The weakly tied camera's orientation is the least certain (its centre's precision also
  // depends on its own views: measured 16.9 mm against 18.1 for cam0 on this short, noisy take).
  for (int c = 0; c < 2; ++c) {
    if (c == rep.root) continue;
    EXPECT_GT(rep.cameras[2].sigma_rotation_deg,
              rep.cameras[static_cast<std::size_t>(c)].sigma_rotation_deg);
  }
  EXPECT_GT(rep.cameras[2].sigma_centre_mm, 0.0);
  // A lower bar accepts it.
  SolveOptions lenient;
  lenient.min_shared = 2;
  auto l = solve_rig(views, board.spec, lenient);
  ASSERT_TRUE(l.ok()) << l.error().message;
  EXPECT_TRUE(l.value().report.weak_links.empty());
}

// Catches an absurd intrinsic fit accepted without a word (as once: fx 2985.8, fy 2463.2 at
// rms 2.08 px against a true 1038.7 while the others fit at 0.12-0.19 px). Two causes:
//  - two views in five of cam0 disagree (every corner moved by up to 6 px, as in blurred or
//    misread views): the fit must be solved again without them and the rig still solved;
//  - the rig's nominal focal length for cam1 is 1.6 times its true one: the fit (right) is far
//    from it, stays so, and cam1 is excluded with one sentence naming it and why.
TEST(UnseenRigs, ImplausibleFitsAreSolvedAgainOrExcluded) {
  DefaultBoard board;
  std::vector<Camera> truth;
  auto views = small_take(board, truth);
  ASSERT_EQ(views.size(), 3u);
  auto bad = views;
  int corrupted = 0;
  std::mt19937_64 rng(3);
  for (std::size_t k = 0; k < bad[0].views.size(); ++k) {
    if (k % 5 >= 2) continue;
    for (Vec2& p : bad[0].views[k].pixels) {
      p[0] += static_cast<double>(rng() % 12001) / 1000 - 6;
      p[1] += static_cast<double>(rng() % 12001) / 1000 - 6;
    }
    ++corrupted;
  }
  ASSERT_GT(corrupted, 10);
  auto r = solve_rig(bad, board.spec, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("%s", report_summary(r.value()).c_str());
  const auto& cam0 = r.value().report.cameras[0];
  EXPECT_TRUE(cam0.resolved);
  EXPECT_FALSE(cam0.excluded);
  EXPECT_NE(cam0.resolve_reason.find("camera 'cam0': its fit's rms"), std::string::npos)
      << cam0.resolve_reason;
  EXPECT_NE(report_summary(r.value()).find("intrinsics solved again: camera 'cam0'"),
            std::string::npos);
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  std::printf("%s", agreement_summary(a.full).c_str());
  // This short take of three cameras 120 degrees apart is noisy (rms 0.3 px): its uncorrupted
  // solve is at the same level.
  EXPECT_LE(a.focal_rel, 0.005);
  EXPECT_LE(a.rotation_deg, 0.35);

  auto nominal = views;
  nominal[1].camera.K[0][0] *= 1.6;
  nominal[1].camera.K[1][1] *= 1.6;
  auto e = solve_rig(nominal, board.spec, {});
  ASSERT_TRUE(e.ok()) << e.error().message;
  const auto& rep = e.value().report;
  ASSERT_EQ(rep.excluded.size(), 1u);
  EXPECT_EQ(rep.excluded.front().camera, 1);
  EXPECT_NE(rep.excluded.front().reason.find("camera 'cam1' is excluded"), std::string::npos)
      << rep.excluded.front().reason;
  EXPECT_NE(rep.excluded.front().reason.find("from the rig's nominal"), std::string::npos)
      << rep.excluded.front().reason;
  EXPECT_TRUE(rep.cameras[1].excluded);
  EXPECT_FALSE(rep.cameras[0].excluded);
  EXPECT_NE(report_summary(e.value()).find("excluded: camera 'cam1'"), std::string::npos);
}

}  // namespace
}  // namespace mvpd::calib
