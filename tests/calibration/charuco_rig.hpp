// Synthetic calibration rigs for the solver's tests: cameras on a ring (1280x720, with lens
// distortion) whose synthetic charuco sources render the board, detected in memory frame by
// frame (no recording on disk: the CLI tests cover that path), and the comparison of a solved
// rig with the truth after the best rigid alignment (orientations and centres; the scale is known:
// the board's square size).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/camera.hpp"
#include "mvpd/calibration/solve/compare.hpp"
#include "mvpd/calibration/solve/detect.hpp"
#include "mvpd/calibration/solve/solve.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/synthetic_charuco.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd_test {

using mvpd::calib::Camera;
using mvpd::calib::Mat3;
using mvpd::calib::Vec3;

// A camera at `centre` looking at `target`, z up in the world.
inline Camera look_at(const std::string& name, const Vec3& centre, const Vec3& target, double f,
                      const std::array<double, 5>& dist, double cx_off = 0, double cy_off = 0) {
  Camera c;
  c.name = name;
  c.width = 1280;
  c.height = 720;
  c.K = {{{f, 0, 640 + cx_off}, {0, f * 1.001, 360 + cy_off}, {0, 0, 1}}};
  c.dist = dist;
  cv::Vec3d z(target[0] - centre[0], target[1] - centre[1], target[2] - centre[2]);
  z /= cv::norm(z);
  cv::Vec3d x = z.cross(cv::Vec3d(0, 0, 1));
  x /= cv::norm(x);
  const cv::Vec3d y = z.cross(x);
  for (int j = 0; j < 3; ++j) {
    c.R[0][j] = x[j];
    c.R[1][j] = y[j];
    c.R[2][j] = z[j];
  }
  const Vec3 rc = mvpd::calib::multiply(c.R, centre);
  c.t = {-rc[0], -rc[1], -rc[2]};
  return c;
}

// `n` cameras on a ring of `radius` mm at 2.2 m height looking at (0, 0, 1000), focal lengths and
// distortion varying per camera (barrel, k1 -0.12 to -0.28).
inline std::vector<Camera> ring_cameras(int n, double radius, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  };
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n + u(-0.1, 0.1);
    const Vec3 c{radius * std::cos(a), radius * std::sin(a), 2200 + u(-200, 200)};
    cams.push_back(
        look_at("cam" + std::to_string(i), c, {u(-200, 200), u(-200, 200), 1000}, u(850, 1100),
                {u(-0.28, -0.12), u(0.03, 0.09), u(-8e-4, 8e-4), u(-8e-4, 8e-4), u(-0.02, 0.0)},
                u(-15, 15), u(-10, 10)));
  }
  return cams;
}

// A rig nobody tuned for: `n` cameras around the volume in order of azimuth, neighbours spaced
// unevenly (each gap 360/n degrees +- 30 %), `lo`-`hi` mm from the centre, 1.7-2.5 m high,
// looking at a point near (0, 0, 1 m), each with its own focal length (900-1150 px), principal
// point and barrel distortion.
inline std::vector<Camera> random_rig(int n, double lo, double hi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u = [&](double a, double b) {
    return a + (b - a) * static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  };
  std::vector<double> gaps;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    gaps.push_back(u(0.7, 1.3));
    sum += gaps.back();
  }
  std::vector<Camera> cams;
  double a = u(0, 2 * M_PI);
  for (int i = 0; i < n; ++i) {
    const double r = u(lo, hi);
    const Vec3 c{r * std::cos(a), r * std::sin(a), u(1700, 2500)};
    cams.push_back(look_at(
        "cam" + std::to_string(i), c, {u(-300, 300), u(-300, 300), u(800, 1200)}, u(900, 1150),
        {u(-0.28, -0.10), u(0.02, 0.09), u(-8e-4, 8e-4), u(-8e-4, 8e-4), u(-0.02, 0.0)}, u(-15, 15),
        u(-10, 10)));
    a += 2 * M_PI * gaps[static_cast<std::size_t>(i)] / sum;
  }
  return cams;
}

// The most common rig there is: four cameras in the corners of a room (about 5.6 m square, so
// about 4 m from its centre and 90 degrees apart), 2.2-2.5 m high, looking at its middle.
inline std::vector<Camera> four_corner_studio(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u = [&](double a, double b) {
    return a + (b - a) * static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  };
  const double w = u(5400, 5900), d = u(5400, 5900);
  const double corners[4][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  std::vector<Camera> cams;
  for (int i = 0; i < 4; ++i) {
    const Vec3 c{corners[i][0] * w / 2 + u(-100, 100), corners[i][1] * d / 2 + u(-100, 100),
                 u(2200, 2500)};
    cams.push_back(look_at("tcam" + std::to_string(i), c,
                           {u(-200, 200), u(-200, 200), u(900, 1100)}, u(980, 1100),
                           {u(-0.25, -0.12), u(0.03, 0.08), u(-5e-4, 5e-4), u(-5e-4, 5e-4), 0.0},
                           u(-12, 12), u(-8, 8)));
  }
  return cams;
}

// The rig: every camera a synthetic charuco source of `board_path` (the first `floor_frames`
// frames with the board lying on the floor at the world origin).
inline mvpd::config::RigConfig charuco_rig(const std::vector<Camera>& cams,
                                           const std::string& board_path, std::uint64_t seed,
                                           int floor_frames = 0) {
  mvpd::config::RigConfig rig;
  rig.name = "test-ring";
  for (const Camera& c : cams) {
    mvpd::config::CameraConfig cc;
    cc.name = c.name;
    cc.calibration = c;
    mvpd::capture::SyntheticOptions y;
    y.scene = mvpd::capture::SyntheticSceneKind::kCharuco;
    y.board = board_path;
    y.seed = seed;
    y.floor_frames = floor_frames;
    cc.source.device = y;
    cc.source.width = c.width;
    cc.source.height = c.height;
    cc.source.fps = 10;
    cc.source.pixel_format = "mono8";
    rig.cameras.push_back(cc);
  }
  return rig;
}

// A frame about to be detected: (camera, frame index, grey pixels) -> may paint into it.
using FrameHook = std::function<void(int camera, std::int64_t frame, cv::Mat& gray)>;

// Renders frames 0..frames-1 of every camera and detects the board in each (two threads).
inline std::vector<mvpd::calib::CameraViews> render_and_detect(
    const mvpd::config::RigConfig& rig, const mvpd::calib::CharucoBoardSpec& board, int frames,
    const FrameHook& hook = {}) {
  std::vector<std::shared_ptr<mvpd::capture::SyntheticScene>> scenes;
  std::vector<std::shared_ptr<mvpd::capture::CharucoScene>> charuco;
  std::vector<std::unique_ptr<mvpd::capture::Source>> sources;
  for (int i = 0; i < static_cast<int>(rig.cameras.size()); ++i) {
    auto s = mvpd::capture::make_source(rig, i, {}, scenes, &charuco);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
    if (!s.ok()) return {};
    EXPECT_TRUE(s.value()->open().ok());
    sources.push_back(std::move(s).value());
  }
  const mvpd::calib::CharucoDetector detector(board);
  std::vector<mvpd::calib::CameraViews> out(rig.cameras.size());
  auto work = [&](std::size_t first, std::size_t step) {
    for (std::size_t c = first; c < rig.cameras.size(); c += step) {
      auto* src = dynamic_cast<mvpd::capture::CharucoSource*>(sources[c].get());
      const int w = src->geometry().width, h = src->geometry().height;
      cv::Mat gray(h, w, CV_8UC1);
      out[c].camera = rig.cameras[c].calibration;
      for (int f = 0; f < frames; ++f) {
        src->render(f, gray.data);
        if (hook) hook(static_cast<int>(c), f, gray);
        mvpd::calib::BoardView v = detector.detect(gray.data, w, h, gray.step, 1);
        ++out[c].frames;
        if (v.ids.empty()) continue;
        v.frame = f;
        out[c].views.push_back(std::move(v));
      }
    }
  };
  std::thread t(work, 1, 2);
  work(0, 2);
  t.join();
  return out;
}

struct Agreement {
  double centre_mm = 0;     // worst camera centre distance after alignment
  double rotation_deg = 0;  // worst camera rotation difference after alignment
  double focal_rel = 0;     // worst |f - f_true| / f_true (fx and fy)
  double principal_px = 0;  // worst principal point distance
  mvpd::calib::RigAgreement full;
};

// The best rigid transform from the solved world to the true one (calibration/solve/compare.hpp,
// what `mvpctl calib compare` prints), or none (`align` false), then the worst differences.
// Cameras are matched by position (the tests' rigs name them alike).
inline Agreement compare_rigs(const std::vector<Camera>& truth, const std::vector<Camera>& solved,
                              bool align = true) {
  std::vector<Camera> t = truth, s = solved;
  for (std::size_t i = 0; i < t.size() && i < s.size(); ++i)
    t[i].name = s[i].name = "camera" + std::to_string(i);
  auto r = mvpd::calib::compare_rigs(t, s, align);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  Agreement a;
  if (!r.ok()) return a;
  a.full = r.value();
  a.centre_mm = a.full.centre_mm;
  a.rotation_deg = a.full.rotation_deg;
  a.focal_rel = a.full.focal_rel;
  a.principal_px = a.full.principal_px;
  return a;
}

// `solved` moved into the true world by the alignment of compare_rigs.
inline std::vector<Camera> aligned(const std::vector<Camera>& solved, const Agreement& a) {
  return mvpd::calib::apply_alignment(solved, a.full);
}

}  // namespace mvpd_test
