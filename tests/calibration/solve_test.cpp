// The calibration solver on synthetic rigs (calibration/solve): board views rendered through
// the true, distorted cameras by the synthetic charuco source, detected with OpenCV's aruco, and
// solved; the result is compared with the truth after the best rigid alignment.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "charuco_rig.hpp"
#include "mvpd/calibration/solve/compare.hpp"
#include "mvpd/calibration/solve/report.hpp"

namespace mvpd::calib {
namespace {

namespace fs = std::filesystem;

// The board of the tests: 7x5 squares of 100 mm, 4x4 markers (easy to read at 3 m).
struct BoardFile {
  BoardFile() {
    dir = fs::temp_directory_path() / ("mvpd-solve-test-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    spec.squares_x = 7;
    spec.squares_y = 5;
    spec.square_mm = 100;
    spec.marker_mm = 75;
    spec.dictionary = "DICT_4X4_50";
    path = (dir / "board.yaml").string();
    std::ofstream(path) << board_yaml(spec);
  }
  ~BoardFile() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  fs::path dir;
  std::string path;
  CharucoBoardSpec spec;
};

void print(const SolveResult& r, const mvpd_test::Agreement& a) {
  std::printf("%s", report_summary(r).c_str());
  std::printf("agreement: centres %.3f mm, rotations %.4f deg, focal %.4f %%\n", a.centre_mm,
              a.rotation_deg, 100 * a.focal_rel);
}

// The goals for 1280x720 rigs of the board's size: centres <= 3 mm, rotations <= 0.1 degree,
// focal <= 0.3 %, rms <= 0.3 px. (The take of the synthetic scene spends about half its frames
// holding the board where neighbours both see it; measured here 0.057 degree with three cameras
// and 0.058 with eight, against 0.034 and 0.045 with the earlier take of close-ups and random
// spots, which left wide rigs untied.)
void expect_accurate(const SolveResult& r, const mvpd_test::Agreement& a) {
  EXPECT_LE(a.centre_mm, 3.0);
  EXPECT_LE(a.rotation_deg, 0.1);
  EXPECT_LE(a.focal_rel, 0.003);
  for (const auto& c : r.report.cameras) EXPECT_LE(c.rms_px, 0.3) << c.name;
}

// Catches a solver that does not recover a distorted rig (wrong projection model, a sign in the
// chaining of extrinsics, a bundle adjustment that stops early): 3 cameras, the goals above.
TEST(Solve, ThreeCameraRigMeetsTheAccuracyGoals) {
  BoardFile board;
  const auto truth = mvpd_test::ring_cameras(3, 3000, 11);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 5);
  auto views = mvpd_test::render_and_detect(rig, board.spec, 150);
  ASSERT_EQ(views.size(), 3u);
  auto r = solve_rig(views, board.spec, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  print(r.value(), a);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto& t = truth[i];
    const auto& c = r.value().cameras[i];
    std::printf("%s: fx %.2f/%.2f cx %.2f/%.2f cy %.2f/%.2f k1 %.4f/%.4f k2 %.4f/%.4f\n",
                t.name.c_str(), c.fx(), t.fx(), c.cx(), t.cx(), c.cy(), t.cy(), c.dist[0],
                t.dist[0], c.dist[1], t.dist[1]);
  }
  expect_accurate(r.value(), a);
}

// The same on an 8-camera ring (neighbours 45 degrees apart, every camera its own lens).
TEST(Solve, EightCameraRingMeetsTheAccuracyGoals) {
  BoardFile board;
  const auto truth = mvpd_test::ring_cameras(8, 3200, 23);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 9);
  auto views = mvpd_test::render_and_detect(rig, board.spec, 200);
  ASSERT_EQ(views.size(), 8u);
  auto r = solve_rig(views, board.spec, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  print(r.value(), a);
  expect_accurate(r.value(), a);
}

// Catches a board-on-floor world that is not the floor's: z down instead of up, the origin at the
// board's corner instead of its centre, axes swapped, or the floor taken from another frame. The
// scene lays the board on the floor at the true world's origin (columns along x) for its first
// frames, so the solved rig must come out in the true world itself, with no alignment.
TEST(Solve, BoardOnFloorSolvesInTheTrueWorld) {
  BoardFile board;
  const auto truth = mvpd_test::ring_cameras(3, 3000, 11);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 5, 4);
  auto views = mvpd_test::render_and_detect(rig, board.spec, 150);
  ASSERT_EQ(views.size(), 3u);
  SolveOptions options;
  options.origin.kind = WorldOrigin::Kind::kBoardOnFloor;  // default frame: the first with it
  auto r = solve_rig(views, board.spec, options);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().report.world_frame, 0);
  const auto direct = mvpd_test::compare_rigs(truth, r.value().cameras, false);
  const auto best = mvpd_test::compare_rigs(truth, r.value().cameras, true);
  std::printf("%s", agreement_summary(direct.full).c_str());
  std::printf("%s", agreement_summary(best.full).c_str());
  EXPECT_LE(direct.centre_mm, 4.0);
  EXPECT_LE(direct.rotation_deg, 0.08);
  // The floor's world is the true one up to the floor board's pose error.
  EXPECT_LE(best.full.alignment_deg, 0.08);
  EXPECT_LE(best.full.alignment_mm, 4.0);
}

}  // namespace
}  // namespace mvpd::calib

namespace mvpd::calib {
namespace {

// Catches a camera with too few views being solved into nonsense intrinsics, or a solver that
// cannot use it with the rig's intrinsics: only 4 of its views are kept.
TEST(Solve, CameraWithFewViewsNeedsFixedIntrinsics) {
  BoardFile board;
  const auto truth = mvpd_test::ring_cameras(4, 3000, 31);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 4);
  auto views = mvpd_test::render_and_detect(rig, board.spec, 100);
  ASSERT_EQ(views.size(), 4u);
  // cam3 keeps 4 views that another camera shares.
  std::vector<BoardView> few;
  for (const BoardView& v : views[3].views) {
    if (few.size() == 4 || v.ids.size() < 12) continue;
    bool shared = false;
    for (int c = 0; c < 3; ++c)
      for (const BoardView& o : views[static_cast<std::size_t>(c)].views)
        shared = shared || (o.frame == v.frame && o.ids.size() >= 12);
    if (shared) few.push_back(v);
  }
  ASSERT_EQ(few.size(), 4u);
  views[3].views = few;
  auto solved = solve_rig(views, board.spec, {});
  ASSERT_FALSE(solved.ok());
  EXPECT_EQ(solved.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(solved.error().message.find("camera 'cam3'"), std::string::npos)
      << solved.error().message;
  EXPECT_NE(solved.error().message.find("--intrinsics fixed"), std::string::npos);
  SolveOptions fixed;
  fixed.intrinsics = IntrinsicsMode::kFixed;  // the views carry the true intrinsics
  auto r = solve_rig(views, board.spec, fixed);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GE(r.value().report.cameras[3].frames_used, 3);  // one may be dropped as an outlier
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  print(r.value(), a);
  // The weakly seen camera is placed, if less precisely than the goals for well-seen cameras
  // (measured 5.2 mm).
  EXPECT_LE(a.centre_mm, 8.0);
  EXPECT_LE(a.rotation_deg, 0.2);
}

// Catches a camera whose views never overlap another's being placed anyway (it would get an
// arbitrary pose) or failing with an unclear message: a fourth camera on the ring looks outward,
// so it sees the board only when the board is held in front of it.
TEST(Solve, CameraThatNeverSharesAViewIsNamed) {
  BoardFile board;
  auto truth = mvpd_test::ring_cameras(3, 3000, 41);
  truth.push_back(mvpd_test::look_at("outward", {0, -3000, 2000}, {0, -6000, 1200}, 950,
                                     {-0.2, 0.05, 0, 0, 0}));
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 6);
  auto views = mvpd_test::render_and_detect(rig, board.spec, 60);
  ASSERT_EQ(views.size(), 4u);
  // The take holds the board where neighbours both see it, the outward camera included: its
  // views that another camera shares are removed, as in a take that never tied it.
  std::vector<BoardView> alone;
  for (const BoardView& v : views[3].views) {
    bool shared = false;
    for (int c = 0; c < 3; ++c)
      for (const BoardView& o : views[static_cast<std::size_t>(c)].views)
        shared = shared || (o.frame == v.frame && !o.ids.empty());
    if (!shared) alone.push_back(v);
  }
  views[3].views = alone;
  EXPECT_GT(views[3].views.size(), 0u) << "the outward camera must see the board on its own";
  SolveOptions fixed;  // so that its few views do not stop the solve before the connectivity
  fixed.intrinsics = IntrinsicsMode::kFixed;
  auto r = solve_rig(views, board.spec, fixed);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(r.error().message.find("camera 'outward' never saw the board in a frame"),
            std::string::npos)
      << r.error().message;
}

// Catches a recording without the board ending in a crash, an empty rig or a vague error.
TEST(Solve, RecordingWithoutTheBoardIsAnError) {
  BoardFile board;
  const auto truth = mvpd_test::ring_cameras(3, 3000, 11);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 5);
  auto views = mvpd_test::render_and_detect(
      rig, board.spec, 10, [](int, std::int64_t, cv::Mat& gray) { gray.setTo(cv::Scalar(120)); });
  auto r = solve_rig(views, board.spec, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(r.error().message.find("no ChArUco board was found in any frame"), std::string::npos)
      << r.error().message;
}

// Catches mis-detected markers corrupting the calibration: in a fifth of cam0's frames a copy of a
// board marker is painted where the board is not (its corners are then interpolated in the wrong
// place). The detector's consistency check and the solver's outlier rejection must keep the
// accuracy goals, and the report must count what was rejected.
TEST(Solve, MisdetectedMarkersAreRejected) {
  BoardFile board;
  const auto truth = mvpd_test::ring_cameras(3, 3000, 11);
  const auto rig = mvpd_test::charuco_rig(truth, board.path, 5);
  cv::Mat marker;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), 2, 60, marker,
                        1);
  auto views = mvpd_test::render_and_detect(
      rig, board.spec, 150, [&](int camera, std::int64_t frame, cv::Mat& gray) {
        if (camera != 0 || frame % 5 != 0) return;
        const int x = static_cast<int>(40 + (frame * 37) % 1100), y = 40 + (frame * 53) % 600;
        cv::Mat quiet(gray, cv::Rect(x - 10, y - 10, 80, 80));
        quiet.setTo(cv::Scalar(215));
        marker.copyTo(gray(cv::Rect(x, y, 60, 60)));
      });
  auto r = solve_rig(views, board.spec, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto a = mvpd_test::compare_rigs(truth, r.value().cameras);
  print(r.value(), a);
  const auto& cam0 = r.value().report.cameras[0];
  EXPECT_GT(cam0.rejected_at_detection + cam0.outliers, 0);
  expect_accurate(r.value(), a);
}

}  // namespace
}  // namespace mvpd::calib
