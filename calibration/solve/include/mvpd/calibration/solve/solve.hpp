// Calibrating a rig from ChArUco board views (the engine of `mvpctl calib solve`):
//
//   1. per camera, intrinsics K and k1 k2 p1 p2 k3 from its board views (cv::calibrateCamera),
//      unless they are fixed (taken from the input rig). A fit that is implausible (its rms far
//      above the other cameras', fx/fy or the principal point off, the focal length far from the
//      rig's nominal one) is solved again from all its views, dropping views and corners that do
//      not agree; a camera still implausible is excluded (SolveReport::excluded says why);
//   2. the board pose of each view (solvePnP), and for each pair of cameras that saw the board
//      in the same frames, their relative pose (the medoid over those frames);
//   3. initial extrinsics chained over a maximum spanning tree of the cameras (edge weight:
//      frames seen by both), rooted at the best-connected camera;
//   4. a Ceres bundle adjustment over every camera's extrinsics (and intrinsics unless fixed) and
//      every frame's board pose, with a Huber loss; corners far off (5 robust sigmas, at least
//      outlier_px) and views whose corners are all off (rms over 3x the median view's) are
//      reported as outliers, dropped, and the adjustment is run again;
//   5. the expected precision of every camera's pose (the bundle adjustment's covariance,
//      relative to the spanning tree's root) and the weak links: spanning-tree edges whose cameras
//      share fewer than min_shared views, each named with what to record;
//   6. the world frame: the board of a chosen frame, or the floor from a frame where the board
//      lies on it; millimetres (the board's square size sets the scale).
//
// solve_rig() blocks for the whole computation (seconds to minutes), on the calling thread
// (Ceres uses `threads`). It calls options.progress from that thread. Thread-safe otherwise.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/camera.hpp"
#include "mvpd/calibration/solve/detect.hpp"

namespace mvpd::calib {

enum class IntrinsicsMode { kSolve, kFixed };

// The lens distortion coefficients solved (with IntrinsicsMode::kSolve); the others stay 0. A
// user's choice as in Anipose and MC-Calib: k3 (and, for near-ideal lenses, the tangential terms)
// are poorly determined by views that do not reach the image corners, and a free k3 trades off
// against k1, k2 and the principal point.
enum class DistortionModel {
  kK1K2P1P2K3,  // OpenCV's full 5-coefficient model (default)
  kK1K2P1P2,    // k3 = 0 (OpenCV's CALIB_FIX_K3)
  kK1K2,        // k3 = p1 = p2 = 0 (CALIB_FIX_K3 | CALIB_ZERO_TANGENT_DIST)
};

struct WorldOrigin {
  enum class Kind {
    kFrame,         // world = the board of `frame`: origin at its outer top-left corner, x along
                    // its columns, y against its rows, z out of its printed face
    kBoardOnFloor,  // the board of `frame` lies on the floor: z up (out of the face), z = 0 on
                    // the floor, origin at the board's centre, x along its columns. The frames
                    // next to it where the board lies still (initial pose within 50 mm and
                    // 1 degree) are one board pose in the adjustment: a board left on the
                    // floor for a second is seen by every camera in every one of those frames.
  };
  Kind kind = Kind::kFrame;
  std::int64_t frame = -1;  // -1: kFrame the frame seen by most cameras, kBoardOnFloor the first
                            // frame with the board
};

struct SolveOptions {
  IntrinsicsMode intrinsics = IntrinsicsMode::kSolve;
  DistortionModel distortion = DistortionModel::kK1K2P1P2K3;
  WorldOrigin origin;
  int min_corners = 6;           // views with fewer corners are skipped (and counted)
  int min_intrinsics_views = 6;  // views a camera needs for its intrinsics to be solved
  double outlier_px = 0.5;  // least residual that can make an outlier (the bar adapts above it)
  int min_shared = 20;      // a spanning-tree edge sharing fewer views is a weak link (reported)
  // Plausibility of a camera's intrinsic fit: its rms at most this many times the median of
  // the other cameras' (and over 0.5 px), |fx/fy - 1|, the principal point's distance from the
  // image centre (fraction of the image size), the focal length's distance from the input
  // camera's (the rig's nominal value, when it has one).
  double max_rms_ratio = 4;
  double max_aspect_deviation = 0.05;
  double max_principal_offset = 0.15;
  double max_focal_deviation = 0.25;
  int threads = 2;
  std::function<void(const std::string&)> progress;  // one line per step; may be empty
};

// One camera: its name and image size, its initial calibration (the intrinsics used when
// fixed), and its detections.
struct CameraViews {
  Camera camera;
  std::vector<BoardView> views;  // every frame in which the board was detected at all
  std::int64_t frames = 0;       // frames read
};

struct Outlier {
  int camera = 0;
  std::int64_t frame = 0;
  int corner = 0;
  double error_px = 0;
};

struct CameraReport {
  std::string name;
  int width = 0, height = 0;
  std::int64_t frames = 0;    // frames read
  int frames_with_board = 0;  // frames with any corner
  int frames_skipped = 0;     // too few corners (< min_corners)
  int frames_used = 0;        // views in the bundle adjustment
  int corners_used = 0;       // inlier observations
  int outliers = 0;
  int rejected_at_detection = 0;  // corners dropped by the detector's consistency check
  double rms_px = 0;              // reprojection RMS over the inliers
  double max_px = 0;
  std::vector<std::array<double, 3>> corners;  // inlier (u, v, error px), for coverage images
  double intrinsics_rms_px = 0;  // the per-camera fit (cv::calibrateCamera), before adjustment
  int intrinsics_views = 0;      // views that fit used
  bool resolved = false;         // the first fit was implausible and was solved again robustly
  std::string resolve_reason;    // why (one sentence), when resolved
  // Expected precision from the bundle adjustment (standard deviations, relative to the root
  // camera, which is held fixed: 0 for it): camera centre (mm) and rotation (degrees).
  double sigma_centre_mm = 0;
  double sigma_rotation_deg = 0;
  bool excluded = false;
};

// A spanning-tree edge whose cameras share fewer views than SolveOptions::min_shared: the
// sentence names the camera(s) on the weak side and what to record.
struct WeakLink {
  int parent = 0, child = 0;
  int shared = 0;
  std::string sentence;
};

// A camera left out of the rig, and why (one sentence naming it).
struct Exclusion {
  int camera = 0;
  std::string reason;
};

struct SolveReport {
  std::vector<CameraReport> cameras;
  std::vector<std::vector<int>> shared_frames;  // [i][j]: frames used by both cameras
  std::vector<std::pair<int, int>> tree;        // spanning-tree edges (parent, child)
  int root = 0;
  int board_poses = 0;
  double initial_rms_px = 0;
  double rms_px = 0;
  int iterations = 0;
  std::vector<Outlier> outliers;
  int outlier_views = 0;   // views dropped whole (their corners are in `outliers` too)
  std::string intrinsics;  // "solved" or "fixed"
  std::string world;       // how the world frame was chosen, in words
  std::int64_t world_frame = -1;
  int min_shared = 0;  // the bar weak_links were judged by
  std::vector<WeakLink> weak_links;
  std::vector<Exclusion> excluded;  // cameras not calibrated (their Camera is the input's)
};

struct SolveResult {
  std::vector<Camera> cameras;  // same order and names as the input
  SolveReport report;
};

// Errors (kInvalidInput, one sentence naming the camera): no board in any frame; a camera with no
// usable view; a camera with too few views for its intrinsics (suggests --intrinsics fixed); a
// camera that never sees the board in a frame another camera sees too; an origin frame without
// the board; every camera excluded. kInternal when the optimiser fails. A camera excluded for an
// implausible fit is not an error: the others are solved and report.excluded names it.
Result<SolveResult> solve_rig(const std::vector<CameraViews>& cameras,
                              const CharucoBoardSpec& board, const SolveOptions& options);

}  // namespace mvpd::calib
