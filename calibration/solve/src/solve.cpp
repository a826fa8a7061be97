#include "mvpd/calibration/solve/solve.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>

namespace mvpd::calib {
namespace {

// A rigid transform x_dst = R x_src + t.
struct Rigid {
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t{0, 0, 0};
};
Rigid compose(const Rigid& a, const Rigid& b) {  // a after b
  return {a.R * b.R, a.R * b.t + a.t};
}
Rigid inverse(const Rigid& a) {
  const cv::Matx33d Rt = a.R.t();
  return {Rt, -(Rt * a.t)};
}
double angle_between(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d d = a.t() * b;
  const double c = std::clamp((cv::trace(d) - 1) / 2, -1.0, 1.0);
  return std::acos(c);
}
void to_params(const Rigid& r, double* p) {
  cv::Vec3d aa;
  cv::Rodrigues(r.R, aa);
  for (int i = 0; i < 3; ++i) {
    p[i] = aa[i];
    p[3 + i] = r.t[i];
  }
}
Rigid from_params(const double* p) {
  Rigid r;
  cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), r.R);
  r.t = {p[3], p[4], p[5]};
  return r;
}

// The projection of calibration/camera.cpp (OpenCV's radial-tangential model), on a board point.
struct ReprojectionError {
  double u, v, X, Y;
  template <typename T>
  bool operator()(const T* camera, const T* intr, const T* board, T* residual) const {
    const T pb[3] = {T(X), T(Y), T(0)};
    T pw[3], pc[3];
    ceres::AngleAxisRotatePoint(board, pb, pw);
    for (int i = 0; i < 3; ++i) pw[i] += board[3 + i];
    ceres::AngleAxisRotatePoint(camera, pw, pc);
    for (int i = 0; i < 3; ++i) pc[i] += camera[3 + i];
    const T x = pc[0] / pc[2], y = pc[1] / pc[2];
    const T r2 = x * x + y * y;
    const T radial = T(1) + intr[4] * r2 + intr[5] * r2 * r2 + intr[8] * r2 * r2 * r2;
    const T tan = intr[6] * y + intr[7] * x;
    const T xd = x * (radial + T(2) * tan) + intr[7] * r2;
    const T yd = y * (radial + T(2) * tan) + intr[6] * r2;
    residual[0] = intr[0] * xd + intr[2] - T(u);
    residual[1] = intr[1] * yd + intr[3] - T(v);
    return true;
  }
};

struct Observation {
  int camera;
  int frame;              // index into the board poses
  std::int64_t recorded;  // the recording's frame (set)
  int corner;
  double u, v, X, Y;
  bool inlier = true;
};

class Progress {
 public:
  explicit Progress(const std::function<void(const std::string&)>& f) : f_(f) {}
  void operator()(const std::string& line) const {
    if (f_) f_(line);
  }

 private:
  const std::function<void(const std::string&)>& f_;
};

class IterationReporter : public ceres::IterationCallback {
 public:
  IterationReporter(const Progress& progress, std::size_t residuals, std::string pass)
      : progress_(progress), residuals_(residuals), pass_(std::move(pass)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration % 5 == 0 || s.step_is_successful == false) {
      std::ostringstream line;
      line << "bundle adjustment (" << pass_ << "): iteration " << s.iteration << ", cost "
           << s.cost;
      progress_(line.str());
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const Progress& progress_;
  std::size_t residuals_;
  std::string pass_;
};

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace

Result<SolveResult> solve_rig(const std::vector<CameraViews>& input, const CharucoBoardSpec& board,
                              const SolveOptions& options) {
  const Progress progress(options.progress);
  const int n = static_cast<int>(input.size());
  if (n == 0) return make_error(ErrorCode::kInvalidInput, "no cameras to calibrate");
  SolveReport report;
  report.intrinsics = options.intrinsics == IntrinsicsMode::kSolve ? "solved" : "fixed";
  report.cameras.resize(static_cast<std::size_t>(n));

  // Usable views: enough corners, spread over at least two rows and two columns (a single row of
  // corners does not fix a pose).
  std::vector<std::vector<const BoardView*>> usable(static_cast<std::size_t>(n));
  std::int64_t total_views = 0, max_frames = 0;
  for (int c = 0; c < n; ++c) {
    CameraReport& r = report.cameras[static_cast<std::size_t>(c)];
    const CameraViews& in = input[static_cast<std::size_t>(c)];
    r.name = in.camera.name;
    r.width = in.camera.width;
    r.height = in.camera.height;
    r.frames = in.frames;
    max_frames = std::max(max_frames, in.frames);
    for (const BoardView& v : in.views) {
      if (v.ids.empty()) continue;
      ++r.frames_with_board;
      r.rejected_at_detection += v.rejected_corners;
      std::set<int> rows, cols;
      for (int id : v.ids) {
        rows.insert(id / (board.squares_x - 1));
        cols.insert(id % (board.squares_x - 1));
      }
      if (static_cast<int>(v.ids.size()) < options.min_corners || rows.size() < 2 ||
          cols.size() < 2) {
        ++r.frames_skipped;
        continue;
      }
      usable[static_cast<std::size_t>(c)].push_back(&v);
    }
    total_views += r.frames_with_board;
  }
  if (total_views == 0)
    return make_error(ErrorCode::kInvalidInput,
                      "no ChArUco board was found in any frame of the recording (" +
                          std::to_string(max_frames) + " frames, " + std::to_string(n) +
                          " cameras): is --board the board that was recorded?");
  for (int c = 0; c < n; ++c) {
    const CameraReport& r = report.cameras[static_cast<std::size_t>(c)];
    if (usable[static_cast<std::size_t>(c)].empty())
      return make_error(ErrorCode::kInvalidInput,
                        "camera '" + r.name + "': the board was not seen well enough in any of " +
                            std::to_string(r.frames) + " frames (" +
                            std::to_string(r.frames_with_board) + " with some corners, none with " +
                            std::to_string(options.min_corners) +
                            " or more): move the board through its view");
  }

  auto object_points = [&](const BoardView& v) {
    std::vector<cv::Point3f> pts;
    for (int id : v.ids) {
      double x, y;
      board.corner_position(id, x, y);
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.f);
    }
    return pts;
  };
  auto image_points = [](const BoardView& v) {
    std::vector<cv::Point2f> pts;
    for (const Vec2& p : v.pixels)
      pts.emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]));
    return pts;
  };

  // 1. Intrinsics.
  std::vector<cv::Matx33d> K(static_cast<std::size_t>(n));
  std::vector<cv::Mat> D(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) {
    const auto& views = usable[static_cast<std::size_t>(c)];
    const Camera& cam = input[static_cast<std::size_t>(c)].camera;
    if (options.intrinsics == IntrinsicsMode::kFixed) {
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) K[static_cast<std::size_t>(c)](i, j) = cam.K[i][j];
      D[static_cast<std::size_t>(c)] = (cv::Mat_<double>(1, 5) << cam.dist[0], cam.dist[1],
                                        cam.dist[2], cam.dist[3], cam.dist[4]);
      continue;
    }
    if (static_cast<int>(views.size()) < options.min_intrinsics_views)
      return make_error(ErrorCode::kInvalidInput,
                        "camera '" + cam.name + "': the board was seen well in only " +
                            std::to_string(views.size()) + " frames, too few to solve its " +
                            "intrinsics (at least " + std::to_string(options.min_intrinsics_views) +
                            "): record more views near it, or keep the rig's intrinsics with " +
                            "--intrinsics fixed");
    // At most 40 views, spread over the recording, keep cv::calibrateCamera quick.
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    const std::size_t take = std::min<std::size_t>(40, views.size());
    for (std::size_t k = 0; k < take; ++k) {
      const BoardView& v = *views[k * views.size() / take];
      obj.push_back(object_points(v));
      img.push_back(image_points(v));
    }
    cv::Mat Km, Dm;
    std::vector<cv::Mat> rv, tv;
    double rms = 0;
    try {
      // k3 starts at 0 in every model: from a first solve its extra freedom mostly fits noise.
      int flags = cv::CALIB_FIX_K3;
      if (options.distortion == DistortionModel::kK1K2) flags |= cv::CALIB_ZERO_TANGENT_DIST;
      rms = cv::calibrateCamera(obj, img, cv::Size(cam.width, cam.height), Km, Dm, rv, tv, flags);
    } catch (const cv::Exception& e) {
      return make_error(ErrorCode::kInvalidInput, "camera '" + cam.name +
                                                      "': its board views do not determine "
                                                      "its intrinsics (" +
                                                      std::string(e.what()) + ")");
    }
    K[static_cast<std::size_t>(c)] = cv::Matx33d(Km);
    D[static_cast<std::size_t>(c)] = Dm.reshape(1, 1).colRange(0, 5).clone();
    progress("intrinsics: " + cam.name + ": fx " + fmt(Km.at<double>(0, 0), 1) + ", fy " +
             fmt(Km.at<double>(1, 1), 1) + " from " + std::to_string(take) + " views (rms " +
             fmt(rms) + " px)");
  }

  // 2. Board pose of each view (camera <- board).
  std::vector<std::map<std::int64_t, std::pair<Rigid, const BoardView*>>> pose(
      static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) {
    for (const BoardView* v : usable[static_cast<std::size_t>(c)]) {
      const auto obj = object_points(*v);
      const auto img = image_points(*v);
      cv::Vec3d rvec, tvec;
      bool ok = false;
      try {
        ok = cv::solvePnP(obj, img, K[static_cast<std::size_t>(c)], D[static_cast<std::size_t>(c)],
                          rvec, tvec, false, cv::SOLVEPNP_IPPE);
        if (ok)
          cv::solvePnPRefineLM(obj, img, K[static_cast<std::size_t>(c)],
                               D[static_cast<std::size_t>(c)], rvec, tvec);
      } catch (const cv::Exception&) {
        ok = false;
      }
      if (!ok || tvec[2] <= 0) continue;
      Rigid r;
      cv::Rodrigues(rvec, r.R);
      r.t = tvec;
      pose[static_cast<std::size_t>(c)][v->frame] = {r, v};
    }
  }

  // 3. Pairs and the spanning tree.
  report.shared_frames.assign(static_cast<std::size_t>(n), std::vector<int>(n, 0));
  std::vector<std::vector<Rigid>> relative(static_cast<std::size_t>(n),
                                           std::vector<Rigid>(static_cast<std::size_t>(n)));
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      std::vector<Rigid> candidates;  // i <- j
      for (const auto& [frame, pi] : pose[static_cast<std::size_t>(i)]) {
        auto it = pose[static_cast<std::size_t>(j)].find(frame);
        if (it == pose[static_cast<std::size_t>(j)].end()) continue;
        candidates.push_back(compose(pi.first, inverse(it->second.first)));
      }
      report.shared_frames[i][j] = report.shared_frames[j][i] = static_cast<int>(candidates.size());
      if (candidates.empty()) continue;
      // The medoid: robust to a few bad single-view poses.
      std::size_t best = 0;
      double best_cost = 1e300;
      for (std::size_t a = 0; a < candidates.size(); ++a) {
        double cost = 0;
        for (std::size_t b = 0; b < candidates.size(); ++b)
          cost += cv::norm(candidates[a].t - candidates[b].t) +
                  1000.0 * angle_between(candidates[a].R, candidates[b].R);
        if (cost < best_cost) {
          best_cost = cost;
          best = a;
        }
      }
      relative[i][j] = candidates[best];
      relative[j][i] = inverse(candidates[best]);
    }
  }
  // Root: the best-connected camera. Maximum spanning tree by Prim.
  int root = 0, best_sum = -1;
  for (int i = 0; i < n; ++i) {
    const int sum =
        std::accumulate(report.shared_frames[i].begin(), report.shared_frames[i].end(), 0);
    if (sum > best_sum) {
      best_sum = sum;
      root = i;
    }
  }
  report.root = root;
  std::vector<int> parent(static_cast<std::size_t>(n), -1);
  std::vector<bool> in_tree(static_cast<std::size_t>(n), false);
  std::vector<Rigid> extrinsic(static_cast<std::size_t>(n));  // camera <- root
  in_tree[static_cast<std::size_t>(root)] = true;
  for (int added = 1; added < n; ++added) {
    int bi = -1, bj = -1, bw = 0;
    for (int i = 0; i < n; ++i) {
      if (!in_tree[static_cast<std::size_t>(i)]) continue;
      for (int j = 0; j < n; ++j) {
        if (in_tree[static_cast<std::size_t>(j)]) continue;
        if (report.shared_frames[i][j] > bw) {
          bw = report.shared_frames[i][j];
          bi = i;
          bj = j;
        }
      }
    }
    if (bj < 0) {
      std::vector<std::string> alone;
      for (int j = 0; j < n; ++j)
        if (!in_tree[static_cast<std::size_t>(j)])
          alone.push_back("'" + input[static_cast<std::size_t>(j)].camera.name + "'");
      std::string names;
      for (std::size_t k = 0; k < alone.size(); ++k) names += (k ? ", " : "") + alone[k];
      const int j0 = [&] {
        for (int j = 0; j < n; ++j)
          if (!in_tree[static_cast<std::size_t>(j)]) return j;
        return 0;
      }();
      return make_error(
          ErrorCode::kInvalidInput,
          std::string(alone.size() == 1 ? "camera " : "cameras ") + names +
              " never saw the board in a frame that a camera connected to '" +
              input[static_cast<std::size_t>(root)].camera.name + "' saw too (" + "camera '" +
              input[static_cast<std::size_t>(j0)].camera.name + "' has " +
              std::to_string(pose[static_cast<std::size_t>(j0)].size()) +
              " views, none shared): their views do not overlap the rig's; record the board "
              "where they and a neighbour see it at once");
    }
    parent[static_cast<std::size_t>(bj)] = bi;
    in_tree[static_cast<std::size_t>(bj)] = true;
    extrinsic[static_cast<std::size_t>(bj)] =
        compose(relative[bj][bi], extrinsic[static_cast<std::size_t>(bi)]);
    report.tree.emplace_back(bi, bj);
  }
  {
    std::string line = "extrinsics: spanning tree from '" +
                       input[static_cast<std::size_t>(root)].camera.name + "':";
    for (const auto& [p, c] : report.tree)
      line += " " + input[static_cast<std::size_t>(p)].camera.name + "-" +
              input[static_cast<std::size_t>(c)].camera.name + " (" +
              std::to_string(report.shared_frames[p][c]) + ")";
    progress(line);
  }

  // Board poses (root <- board), from the view with the most corners of each frame.
  std::map<std::int64_t, int> frame_index;
  std::vector<std::int64_t> frames;
  std::vector<Rigid> board_pose;
  {
    std::map<std::int64_t, std::pair<int, int>> best;  // frame -> (corners, camera)
    for (int c = 0; c < n; ++c)
      for (const auto& [frame, p] : pose[static_cast<std::size_t>(c)]) {
        const int corners = static_cast<int>(p.second->ids.size());
        auto it = best.find(frame);
        if (it == best.end() || corners > it->second.first) best[frame] = {corners, c};
      }
    for (const auto& [frame, b] : best) {
      frame_index[frame] = static_cast<int>(frames.size());
      frames.push_back(frame);
      board_pose.push_back(compose(inverse(extrinsic[static_cast<std::size_t>(b.second)]),
                                   pose[static_cast<std::size_t>(b.second)].at(frame).first));
    }
  }

  // 4. Bundle adjustment.
  std::vector<std::array<double, 6>> cam_p(static_cast<std::size_t>(n));
  std::vector<std::array<double, 9>> intr(static_cast<std::size_t>(n));
  std::vector<std::array<double, 6>> board_p(frames.size());
  for (int c = 0; c < n; ++c) {
    to_params(extrinsic[static_cast<std::size_t>(c)], cam_p[static_cast<std::size_t>(c)].data());
    const cv::Matx33d& k = K[static_cast<std::size_t>(c)];
    const cv::Mat& d = D[static_cast<std::size_t>(c)];
    intr[static_cast<std::size_t>(c)] = {k(0, 0),         k(1, 1),         k(0, 2),
                                         k(1, 2),         d.at<double>(0), d.at<double>(1),
                                         d.at<double>(2), d.at<double>(3), d.at<double>(4)};
  }
  for (std::size_t f = 0; f < frames.size(); ++f) to_params(board_pose[f], board_p[f].data());
  std::vector<Observation> obs;
  for (int c = 0; c < n; ++c)
    for (const auto& [frame, p] : pose[static_cast<std::size_t>(c)]) {
      const BoardView& v = *p.second;
      for (std::size_t k = 0; k < v.ids.size(); ++k) {
        Observation o;
        o.camera = c;
        o.frame = frame_index.at(frame);
        o.recorded = frame;
        o.corner = v.ids[k];
        o.u = v.pixels[k][0];
        o.v = v.pixels[k][1];
        board.corner_position(v.ids[k], o.X, o.Y);
        obs.push_back(o);
      }
    }
  auto residual_of = [&](const Observation& o) {
    const ReprojectionError e{o.u, o.v, o.X, o.Y};
    double r[2];
    e(cam_p[static_cast<std::size_t>(o.camera)].data(),
      intr[static_cast<std::size_t>(o.camera)].data(),
      board_p[static_cast<std::size_t>(o.frame)].data(), r);
    return std::sqrt(r[0] * r[0] + r[1] * r[1]);
  };
  auto rms_of = [&] {
    double s = 0;
    std::size_t m = 0;
    for (const Observation& o : obs) {
      if (!o.inlier) continue;
      const double e = residual_of(o);
      s += e * e;
      ++m;
    }
    return m ? std::sqrt(s / m) : 0.0;
  };
  report.initial_rms_px = rms_of();
  progress("bundle adjustment: " + std::to_string(n) + " cameras, " +
           std::to_string(frames.size()) + " board poses, " + std::to_string(obs.size()) +
           " corner observations, initial rms " + fmt(report.initial_rms_px) + " px");

  // Distortion coefficients held at 0 (intr: fx fy cx cy k1 k2 p1 p2 k3).
  std::vector<int> fixed_coefficients;
  if (options.distortion != DistortionModel::kK1K2P1P2K3) fixed_coefficients.push_back(8);
  if (options.distortion == DistortionModel::kK1K2) fixed_coefficients = {6, 7, 8};
  for (int c = 0; c < n && options.intrinsics == IntrinsicsMode::kSolve; ++c)
    for (int k : fixed_coefficients)
      intr[static_cast<std::size_t>(c)][static_cast<std::size_t>(k)] = 0;
  auto adjust = [&](const std::string& pass) -> Status {
    ceres::Problem problem;
    for (const Observation& o : obs) {
      if (!o.inlier) continue;
      auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 9, 6>(
          new ReprojectionError{o.u, o.v, o.X, o.Y});
      problem.AddResidualBlock(cost, new ceres::HuberLoss(1.0),
                               cam_p[static_cast<std::size_t>(o.camera)].data(),
                               intr[static_cast<std::size_t>(o.camera)].data(),
                               board_p[static_cast<std::size_t>(o.frame)].data());
    }
    for (int c = 0; c < n; ++c) {
      if (!problem.HasParameterBlock(cam_p[static_cast<std::size_t>(c)].data())) continue;
      if (c == root) problem.SetParameterBlockConstant(cam_p[static_cast<std::size_t>(c)].data());
      if (options.intrinsics == IntrinsicsMode::kFixed) {
        problem.SetParameterBlockConstant(intr[static_cast<std::size_t>(c)].data());
      } else if (!fixed_coefficients.empty()) {
        problem.SetManifold(intr[static_cast<std::size_t>(c)].data(),
                            new ceres::SubsetManifold(9, fixed_coefficients));
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    so.num_threads = std::max(1, options.threads);
    so.logging_type = ceres::SILENT;
    IterationReporter reporter(progress, obs.size(), pass);
    so.callbacks.push_back(&reporter);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    report.iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable())
      return make_error(ErrorCode::kInternal, "bundle adjustment failed: " + summary.message);
    return {};
  };
  MVPD_TRY(adjust("all observations"));
  // board-on-floor: the board lying still on the floor around the chosen frame is one pose (its
  // frames' observations all constrain it; a single grazing view of a floor board is weak). The
  // still frames are found from the first adjustment's poses (single views are too noisy).
  std::int64_t floor_frame = options.origin.frame;
  bool merged = false;
  if (options.origin.kind == WorldOrigin::Kind::kBoardOnFloor && !frames.empty()) {
    if (floor_frame < 0) floor_frame = frames.front();
    auto it = frame_index.find(floor_frame);
    if (it != frame_index.end()) {
      const std::size_t at = static_cast<std::size_t>(it->second);
      const Rigid ref = from_params(board_p[at].data());
      auto still = [&](std::size_t k) {
        const Rigid p = from_params(board_p[k].data());
        return cv::norm(p.t - ref.t) < 50 && angle_between(p.R, ref.R) < M_PI / 180;
      };
      std::size_t lo = at, hi = at;
      while (lo > 0 && still(lo - 1)) --lo;
      while (hi + 1 < frames.size() && still(hi + 1)) ++hi;
      for (std::size_t k = lo; k <= hi; ++k) frame_index[frames[k]] = static_cast<int>(at);
      for (Observation& o : obs)
        if (o.frame >= static_cast<int>(lo) && o.frame <= static_cast<int>(hi))
          o.frame = static_cast<int>(at);
      if (hi > lo) {
        merged = true;
        progress("world: the board lies still on the floor in frames " +
                 std::to_string(frames[lo]) + " to " + std::to_string(frames[hi]) +
                 ": one board pose");
      }
    }
  }
  // The merged floor pose is adjusted before residuals decide outliers: frame `at`'s own pose
  // came from its few views alone, and judging the other still frames' corners against it would
  // reject the very views that pin the floor.
  if (merged) MVPD_TRY(adjust("the floor board as one pose"));
  {
    std::set<int> distinct;
    for (const Observation& o : obs) distinct.insert(o.frame);
    report.board_poses = static_cast<int>(distinct.size());
  }
  // Outliers: corners far beyond the spread of the rest (median absolute deviation; at least
  // options.outlier_px), then whole views whose corners are all a little off (a blurred or
  // grazing view biases every corner the same way, which no single residual shows).
  {
    std::vector<double> errors;
    for (const Observation& o : obs) errors.push_back(residual_of(o));
    std::vector<double> sorted = errors;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double threshold = std::max(options.outlier_px, 5.0 * 1.4826 * median);
    int dropped = 0;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (errors[k] > threshold) {
        obs[k].inlier = false;
        ++dropped;
        report.outliers.push_back({obs[k].camera, obs[k].recorded, obs[k].corner, errors[k]});
      }
    }
    std::map<std::pair<int, std::int64_t>, std::pair<double, int>> per_view;  // (camera, frame)
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!obs[k].inlier) continue;
      auto& v = per_view[{obs[k].camera, obs[k].recorded}];
      v.first += errors[k] * errors[k];
      ++v.second;
    }
    std::vector<double> view_rms;
    for (const auto& [key, v] : per_view) view_rms.push_back(std::sqrt(v.first / v.second));
    int dropped_views = 0;
    if (!view_rms.empty()) {
      std::vector<double> vs = view_rms;
      std::nth_element(vs.begin(), vs.begin() + vs.size() / 2, vs.end());
      const double view_threshold = std::max(0.5 * threshold, 3.0 * vs[vs.size() / 2]);
      for (const auto& [key, v] : per_view) {
        const double rms = std::sqrt(v.first / v.second);
        if (rms <= view_threshold) continue;
        ++dropped_views;
        for (std::size_t k = 0; k < obs.size(); ++k) {
          if (!obs[k].inlier || obs[k].camera != key.first || obs[k].recorded != key.second)
            continue;
          obs[k].inlier = false;
          ++dropped;
          report.outliers.push_back({obs[k].camera, obs[k].recorded, obs[k].corner, errors[k]});
        }
      }
      report.outlier_views = dropped_views;
      if (dropped > 0)
        progress("bundle adjustment: " + std::to_string(dropped) + " outlier corners (above " +
                 fmt(threshold) + " px, or in " + std::to_string(dropped_views) +
                 " views with rms above " + fmt(view_threshold) + " px) dropped; adjusting again");
    }
    if (dropped > 0 || merged) MVPD_TRY(adjust("inliers"));
  }
  report.rms_px = rms_of();

  // 5. The world frame.
  Rigid world_from_root;  // X_world = R X_root + t
  {
    std::int64_t frame = options.origin.kind == WorldOrigin::Kind::kBoardOnFloor
                             ? floor_frame
                             : options.origin.frame;
    if (frame < 0) {
      if (options.origin.kind == WorldOrigin::Kind::kFrame) {
        int most = -1;
        for (std::int64_t f : frames) {
          int seen = 0;
          for (int c = 0; c < n; ++c) seen += pose[static_cast<std::size_t>(c)].count(f) ? 1 : 0;
          if (seen > most) {
            most = seen;
            frame = f;
          }
        }
      } else {
        frame = frames.front();
      }
    }
    auto it = frame_index.find(frame);
    if (it == frame_index.end()) {
      return make_error(ErrorCode::kInvalidInput,
                        "--origin: the board was not seen well in frame " + std::to_string(frame) +
                            " (it was in " + std::to_string(frames.size()) + " frames, from " +
                            std::to_string(frames.front()) + " to " +
                            std::to_string(frames.back()) + ")");
    }
    report.world_frame = frame;
    const Rigid b = from_params(board_p[static_cast<std::size_t>(it->second)].data());
    // World axes in board axes: x, -y, -z (z out of the printed face).
    const cv::Matx33d F(1, 0, 0, 0, -1, 0, 0, 0, -1);
    if (options.origin.kind == WorldOrigin::Kind::kFrame) {
      world_from_root.R = F * b.R.t();
      world_from_root.t = -(world_from_root.R * b.t);
      report.world = "the board of frame " + std::to_string(frame) +
                     ": origin at its outer top-left corner, x along its columns, z out of its "
                     "face";
    } else {
      const cv::Vec3d centre_board(0.5 * board.width_mm(), 0.5 * board.height_mm(), 0);
      const cv::Vec3d centre = b.R * centre_board + b.t;
      world_from_root.R = F * b.R.t();
      world_from_root.t = -(world_from_root.R * centre);
      report.world = "the floor under the board of frame " + std::to_string(frame) +
                     ": z up, origin at the board's centre, x along its columns";
    }
  }

  SolveResult result;
  const Rigid root_from_world = inverse(world_from_root);
  for (int c = 0; c < n; ++c) {
    Camera cam = input[static_cast<std::size_t>(c)].camera;
    const auto& p = intr[static_cast<std::size_t>(c)];
    cam.K = {{{p[0], 0, p[2]}, {0, p[1], p[3]}, {0, 0, 1}}};
    cam.dist = {p[4], p[5], p[6], p[7], p[8]};
    const Rigid e =
        compose(from_params(cam_p[static_cast<std::size_t>(c)].data()), root_from_world);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) cam.R[i][j] = e.R(i, j);
      cam.t[i] = e.t[i];
    }
    result.cameras.push_back(cam);
  }
  // Per-camera statistics over the final inliers.
  std::vector<double> sum2(static_cast<std::size_t>(n), 0);
  std::vector<std::set<std::int64_t>> used_frames(static_cast<std::size_t>(n));
  for (const Observation& o : obs) {
    CameraReport& r = report.cameras[static_cast<std::size_t>(o.camera)];
    const double e = residual_of(o);
    if (!o.inlier) {
      ++r.outliers;
      continue;
    }
    ++r.corners_used;
    sum2[static_cast<std::size_t>(o.camera)] += e * e;
    r.max_px = std::max(r.max_px, e);
    used_frames[static_cast<std::size_t>(o.camera)].insert(o.recorded);
    r.corners.push_back({o.u, o.v, e});
  }
  for (int c = 0; c < n; ++c) {
    CameraReport& r = report.cameras[static_cast<std::size_t>(c)];
    r.frames_used = static_cast<int>(used_frames[static_cast<std::size_t>(c)].size());
    r.rms_px = r.corners_used ? std::sqrt(sum2[static_cast<std::size_t>(c)] / r.corners_used) : 0;
  }
  progress("bundle adjustment: done, rms " + fmt(report.rms_px) + " px after " +
           std::to_string(report.iterations) + " iterations");
  result.report = std::move(report);
  return result;
}

}  // namespace mvpd::calib
