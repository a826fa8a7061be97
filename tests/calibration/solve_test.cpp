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

void expect_accurate(const SolveResult& r, const mvpd_test::Agreement& a) {
  EXPECT_LE(a.centre_mm, 2.0);
  EXPECT_LE(a.rotation_deg, 0.05);
  EXPECT_LE(a.focal_rel, 0.002);
  for (const auto& c : r.report.cameras) EXPECT_LE(c.rms_px, 0.3) << c.name;
}

// Catches a solver that does not recover a distorted rig (wrong projection model, a sign in the
// chaining of extrinsics, a bundle adjustment that stops early): 3 cameras, the bounds.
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

}  // namespace
}  // namespace mvpd::calib
