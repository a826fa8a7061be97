#include "mvpd/calibration/solve/solve.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include "cv_error.hpp"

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

std::string quoted(const std::string& name) {
  return "'" + name + "'";
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A camera's intrinsic fit (cv::calibrateCamera).
struct IntrinsicFit {
  cv::Matx33d K;
  cv::Mat D;
  double rms = 0;
  int views = 0;
};

// The whole computation of solve_rig, as named steps over shared state (solve.hpp's 1-6).
class RigSolver {
 public:
  RigSolver(const std::vector<CameraViews>& input, const CharucoBoardSpec& board,
            const SolveOptions& options)
      : in_(input),
        board_(board),
        opt_(options),
        progress_(options.progress),
        n_(static_cast<int>(input.size())) {}

  Result<SolveResult> run() {
    if (n_ == 0) return make_error(ErrorCode::kInvalidInput, "no cameras to calibrate");
    MVPD_TRY(select_views());
    MVPD_TRY(solve_intrinsics());
    pose_each_view();
    MVPD_TRY(chain_extrinsics());
    initial_board_poses();
    collect_observations();
    MVPD_TRY(adjust("all observations"));
    // The merged floor pose is adjusted before residuals decide outliers: frame `at`'s own pose
    // came from its few views alone, and judging the other still frames' corners against it
    // would reject the very views that pin the floor.
    const bool merged = merge_floor_board();
    if (merged) MVPD_TRY(adjust("the floor board as one pose"));
    count_board_poses();
    if (reject_outliers() > 0 || merged) MVPD_TRY(adjust("inliers"));
    report_.rms_px = rms_of();
    camera_statistics();
    estimate_precision();
    name_weak_links();
    MVPD_TRY(choose_world());
    progress_("bundle adjustment: done, rms " + fmt(report_.rms_px) + " px after " +
              std::to_string(report_.iterations) + " iterations");
    return result();
  }

 private:
  std::size_t at(int c) const { return static_cast<std::size_t>(c); }
  const std::string& name(int c) const { return in_[at(c)].camera.name; }
  bool excluded(int c) const { return report_.cameras[at(c)].excluded; }

  std::vector<cv::Point3f> object_points(const BoardView& v) const {
    std::vector<cv::Point3f> pts;
    for (int id : v.ids) {
      double x, y;
      board_.corner_position(id, x, y);
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.f);
    }
    return pts;
  }
  static std::vector<cv::Point2f> image_points(const BoardView& v) {
    std::vector<cv::Point2f> pts;
    for (const Vec2& p : v.pixels)
      pts.emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]));
    return pts;
  }

  // Usable views: enough corners, spread over at least two rows and two columns (a single row of
  // corners does not fix a pose).
  Status select_views() {
    report_.intrinsics = opt_.intrinsics == IntrinsicsMode::kSolve ? "solved" : "fixed";
    report_.min_shared = opt_.min_shared;
    report_.cameras.resize(at(n_));
    usable_.resize(at(n_));
    std::int64_t total_views = 0, max_frames = 0;
    for (int c = 0; c < n_; ++c) {
      CameraReport& r = report_.cameras[at(c)];
      const CameraViews& in = in_[at(c)];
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
          rows.insert(id / (board_.squares_x - 1));
          cols.insert(id % (board_.squares_x - 1));
        }
        if (static_cast<int>(v.ids.size()) < opt_.min_corners || rows.size() < 2 ||
            cols.size() < 2) {
          ++r.frames_skipped;
          continue;
        }
        usable_[at(c)].push_back(v);
      }
      total_views += r.frames_with_board;
    }
    if (total_views == 0)
      return make_error(ErrorCode::kInvalidInput,
                        "no ChArUco board was found in any frame of the recording (" +
                            std::to_string(max_frames) + " frames, " + std::to_string(n_) +
                            " cameras): is --board the board that was recorded?");
    for (int c = 0; c < n_; ++c) {
      const CameraReport& r = report_.cameras[at(c)];
      if (usable_[at(c)].empty())
        return make_error(ErrorCode::kInvalidInput,
                          "camera '" + r.name + "': the board was not seen well enough in any of " +
                              std::to_string(r.frames) + " frames (" +
                              std::to_string(r.frames_with_board) +
                              " with some corners, none with " + std::to_string(opt_.min_corners) +
                              " or more): move the board through its view");
    }
    return {};
  }

  // cv::calibrateCamera over `views` (k3 starts at 0 in every model: from a first solve its extra
  // freedom mostly fits noise). With `rvecs`/`tvecs`, the views' board poses too.
  Result<IntrinsicFit> fit(int c, const std::vector<BoardView>& views,
                           std::vector<cv::Mat>* rvecs = nullptr,
                           std::vector<cv::Mat>* tvecs = nullptr) const {
    const Camera& cam = in_[at(c)].camera;
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    for (const BoardView& v : views) {
      obj.push_back(object_points(v));
      img.push_back(image_points(v));
    }
    IntrinsicFit f;
    cv::Mat Km, Dm;
    std::vector<cv::Mat> rv, tv;
    try {
      int flags = cv::CALIB_FIX_K3;
      if (opt_.distortion == DistortionModel::kK1K2) flags |= cv::CALIB_ZERO_TANGENT_DIST;
      f.rms = cv::calibrateCamera(obj, img, cv::Size(cam.width, cam.height), Km, Dm, rv, tv, flags);
    } catch (const cv::Exception& e) {
      return cv_error(e,
                      "camera '" + cam.name + "': its board views do not determine its intrinsics");
    }
    f.K = cv::Matx33d(Km);
    f.D = Dm.reshape(1, 1).colRange(0, 5).clone();
    f.views = static_cast<int>(views.size());
    if (rvecs) *rvecs = rv;
    if (tvecs) *tvecs = tv;
    return f;
  }

  // Why camera c's fit is implausible (empty: plausible). `others_rms`: the median fit rms of the
  // other cameras (0: none to compare with).
  std::string implausibility(int c, const IntrinsicFit& f, double others_rms) const {
    const Camera& cam = in_[at(c)].camera;
    const double fx = f.K(0, 0), fy = f.K(1, 1), cx = f.K(0, 2), cy = f.K(1, 2);
    if (others_rms > 0 && f.rms > 0.5 && f.rms > opt_.max_rms_ratio * others_rms)
      return "its fit's rms " + fmt(f.rms) + " px is " + fmt(f.rms / others_rms, 1) +
             " times the other cameras' " + fmt(others_rms) + " px";
    if (!(fx > 0) || !(fy > 0) || std::fabs(fx / fy - 1) > opt_.max_aspect_deviation)
      return "its fx/fy is " + fmt(fy > 0 ? fx / fy : 0, 3) + " (fx " + fmt(fx, 1) + ", fy " +
             fmt(fy, 1) + ")";
    const double ox = std::fabs(cx - 0.5 * cam.width) / cam.width;
    const double oy = std::fabs(cy - 0.5 * cam.height) / cam.height;
    if (std::max(ox, oy) > opt_.max_principal_offset)
      return "its principal point (" + fmt(cx, 1) + ", " + fmt(cy, 1) + ") is " +
             fmt(100 * std::max(ox, oy), 0) + " % of the image from its centre";
    const double nominal = cam.fx();
    if (nominal > 0 && std::fabs(fx - nominal) > opt_.max_focal_deviation * nominal)
      return "its fx " + fmt(fx, 1) + " is " + fmt(100 * std::fabs(fx - nominal) / nominal, 0) +
             " % from the rig's nominal " + fmt(nominal, 1);
    return {};
  }

  // Solved again from all the camera's views: views and corners that do not agree with the fit
  // (beyond 5 robust sigmas of the corners' residuals, at least 1 px; views whose rms is over 3
  // times the median view's) are dropped, and the fit is repeated until none is.
  Result<IntrinsicFit> robust_fit(int c) const {
    std::vector<BoardView> views = usable_[at(c)];
    if (views.size() > 200) {  // spread over the recording: calibrateCamera grows with views
      std::vector<BoardView> spread;
      for (std::size_t k = 0; k < 200; ++k) spread.push_back(views[k * views.size() / 200]);
      views = std::move(spread);
    }
    IntrinsicFit f;
    for (int round = 0; round < 6; ++round) {
      if (static_cast<int>(views.size()) < opt_.min_intrinsics_views) break;
      std::vector<cv::Mat> rv, tv;
      MVPD_ASSIGN_OR_RETURN(f, fit(c, views, &rv, &tv));
      std::vector<std::vector<double>> err(views.size());
      std::vector<double> all, view_rms;
      for (std::size_t k = 0; k < views.size(); ++k) {
        std::vector<cv::Point2f> proj;
        cv::projectPoints(object_points(views[k]), rv[k], tv[k], f.K, f.D, proj);
        double s = 0;
        for (std::size_t i = 0; i < proj.size(); ++i) {
          const double e =
              std::hypot(proj[i].x - views[k].pixels[i][0], proj[i].y - views[k].pixels[i][1]);
          err[k].push_back(e);
          all.push_back(e);
          s += e * e;
        }
        view_rms.push_back(std::sqrt(s / std::max<std::size_t>(1, proj.size())));
      }
      const double corner_bar = std::max(1.0, 5 * 1.4826 * median_of(all));
      const double view_bar = std::max(1.0, 3 * median_of(view_rms));
      std::vector<BoardView> kept;
      bool dropped = false;
      for (std::size_t k = 0; k < views.size(); ++k) {
        if (view_rms[k] > view_bar) {
          dropped = true;
          continue;
        }
        BoardView v = views[k];
        v.ids.clear();
        v.pixels.clear();
        for (std::size_t i = 0; i < err[k].size(); ++i) {
          if (err[k][i] > corner_bar) {
            dropped = true;
            continue;
          }
          v.ids.push_back(views[k].ids[i]);
          v.pixels.push_back(views[k].pixels[i]);
        }
        if (static_cast<int>(v.ids.size()) >= opt_.min_corners) kept.push_back(std::move(v));
      }
      if (!dropped) break;
      views = std::move(kept);
    }
    return f;
  }

  // 1. Intrinsics, with the plausibility checks.
  Status solve_intrinsics() {
    K_.resize(at(n_));
    D_.resize(at(n_));
    if (opt_.intrinsics == IntrinsicsMode::kFixed) {
      for (int c = 0; c < n_; ++c) {
        const Camera& cam = in_[at(c)].camera;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) K_[at(c)](i, j) = cam.K[i][j];
        D_[at(c)] = (cv::Mat_<double>(1, 5) << cam.dist[0], cam.dist[1], cam.dist[2], cam.dist[3],
                     cam.dist[4]);
      }
      return {};
    }
    std::vector<IntrinsicFit> fits(at(n_));
    for (int c = 0; c < n_; ++c) {
      const auto& views = usable_[at(c)];
      if (static_cast<int>(views.size()) < opt_.min_intrinsics_views)
        return make_error(ErrorCode::kInvalidInput,
                          "camera '" + name(c) + "': the board was seen well in only " +
                              std::to_string(views.size()) + " frames, too few to solve its " +
                              "intrinsics (at least " + std::to_string(opt_.min_intrinsics_views) +
                              "): record more views near it, or keep the rig's intrinsics with " +
                              "--intrinsics fixed");
      // At most 40 views, spread over the recording, keep cv::calibrateCamera quick.
      std::vector<BoardView> take;
      const std::size_t m = std::min<std::size_t>(40, views.size());
      for (std::size_t k = 0; k < m; ++k) take.push_back(views[k * views.size() / m]);
      MVPD_ASSIGN_OR_RETURN(fits[at(c)], fit(c, take));
      progress_("intrinsics: " + name(c) + ": fx " + fmt(fits[at(c)].K(0, 0), 1) + ", fy " +
                fmt(fits[at(c)].K(1, 1), 1) + " from " + std::to_string(m) + " views (rms " +
                fmt(fits[at(c)].rms) + " px)");
    }
    auto others_rms = [&](int c) {
      std::vector<double> v;
      for (int o = 0; o < n_; ++o)
        if (o != c) v.push_back(fits[at(o)].rms);
      return median_of(v);
    };
    int kept = 0;
    for (int c = 0; c < n_; ++c) {
      CameraReport& r = report_.cameras[at(c)];
      const std::string why = implausibility(c, fits[at(c)], others_rms(c));
      if (!why.empty()) {
        r.resolved = true;
        r.resolve_reason = "camera '" + name(c) + "': " + why;
        progress_("intrinsics: " + r.resolve_reason +
                  ": solving it again from all its views, dropping views and corners that do "
                  "not agree");
        MVPD_ASSIGN_OR_RETURN(fits[at(c)], robust_fit(c));
        const std::string still = implausibility(c, fits[at(c)], others_rms(c));
        progress_("intrinsics: " + name(c) + ": fx " + fmt(fits[at(c)].K(0, 0), 1) + ", fy " +
                  fmt(fits[at(c)].K(1, 1), 1) + " from " + std::to_string(fits[at(c)].views) +
                  " agreeing views (rms " + fmt(fits[at(c)].rms) + " px)" +
                  (still.empty() ? "" : ": still implausible"));
        if (!still.empty()) {
          r.excluded = true;
          report_.excluded.push_back(
              {c, "camera '" + name(c) + "' is excluded: its intrinsic fit stays implausible " +
                      "after dropping the views and corners that do not agree (" + still +
                      "): record close-ups of the board filling much of its image at different "
                      "tilts, or keep the rig's intrinsics with --intrinsics fixed"});
          usable_[at(c)].clear();
          continue;
        }
      }
      r.intrinsics_rms_px = fits[at(c)].rms;
      r.intrinsics_views = fits[at(c)].views;
      K_[at(c)] = fits[at(c)].K;
      D_[at(c)] = fits[at(c)].D;
      ++kept;
    }
    if (kept == 0)
      return make_error(ErrorCode::kInvalidInput,
                        report_.excluded.front().reason + " (and so is every other camera)");
    return {};
  }

  // 2. Board pose of each usable view (camera <- board).
  void pose_each_view() {
    pose_.resize(at(n_));
    for (int c = 0; c < n_; ++c) {
      for (const BoardView& v : usable_[at(c)]) {
        const auto obj = object_points(v);
        const auto img = image_points(v);
        cv::Vec3d rvec, tvec;
        bool ok = false;
        try {
          ok = cv::solvePnP(obj, img, K_[at(c)], D_[at(c)], rvec, tvec, false, cv::SOLVEPNP_IPPE);
          if (ok) cv::solvePnPRefineLM(obj, img, K_[at(c)], D_[at(c)], rvec, tvec);
        } catch (const cv::Exception& e) {
          // A degenerate view: left out, as one solvePnP could not place.
          progress_(cv_error(e, "camera '" + name(c) + "': frame " + std::to_string(v.frame) +
                                    " left out: its board pose cannot be found")
                        .message);
          ok = false;
        }
        if (!ok || tvec[2] <= 0) continue;
        Rigid r;
        cv::Rodrigues(rvec, r.R);
        r.t = tvec;
        pose_[at(c)][v.frame] = {r, &v};
      }
    }
  }

  // 3. Pairs (the medoid relative pose over the frames both saw), the maximum spanning tree
  // (edge weight: shared frames) from the best-connected camera, extrinsics chained along it.
  Status chain_extrinsics() {
    report_.shared_frames.assign(at(n_), std::vector<int>(at(n_), 0));
    std::vector<std::vector<Rigid>> relative(at(n_), std::vector<Rigid>(at(n_)));
    for (int i = 0; i < n_; ++i) {
      for (int j = i + 1; j < n_; ++j) {
        std::vector<Rigid> candidates;  // i <- j
        for (const auto& [frame, pi] : pose_[at(i)]) {
          auto it = pose_[at(j)].find(frame);
          if (it == pose_[at(j)].end()) continue;
          candidates.push_back(compose(pi.first, inverse(it->second.first)));
        }
        report_.shared_frames[at(i)][at(j)] = report_.shared_frames[at(j)][at(i)] =
            static_cast<int>(candidates.size());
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
        relative[at(i)][at(j)] = candidates[best];
        relative[at(j)][at(i)] = inverse(candidates[best]);
      }
    }
    int best_sum = -1;
    for (int i = 0; i < n_; ++i) {
      if (excluded(i)) continue;
      const auto& row = report_.shared_frames[at(i)];
      const int sum = std::accumulate(row.begin(), row.end(), 0);
      if (sum > best_sum) {
        best_sum = sum;
        root_ = i;
      }
    }
    report_.root = root_;
    std::vector<bool> in_tree(at(n_), false);
    extrinsic_.assign(at(n_), Rigid{});  // camera <- root
    in_tree[at(root_)] = true;
    int to_add = 0;
    for (int c = 0; c < n_; ++c) to_add += (!excluded(c) && c != root_) ? 1 : 0;
    for (int added = 0; added < to_add; ++added) {
      int bi = -1, bj = -1, bw = 0;
      for (int i = 0; i < n_; ++i) {
        if (!in_tree[at(i)]) continue;
        for (int j = 0; j < n_; ++j) {
          if (in_tree[at(j)] || excluded(j)) continue;
          if (report_.shared_frames[at(i)][at(j)] > bw) {
            bw = report_.shared_frames[at(i)][at(j)];
            bi = i;
            bj = j;
          }
        }
      }
      if (bj < 0) return unconnected(in_tree);
      in_tree[at(bj)] = true;
      extrinsic_[at(bj)] = compose(relative[at(bj)][at(bi)], extrinsic_[at(bi)]);
      report_.tree.emplace_back(bi, bj);
    }
    std::string line = "extrinsics: spanning tree from '" + name(root_) + "':";
    for (const auto& [p, c] : report_.tree)
      line += " " + name(p) + "-" + name(c) + " (" +
              std::to_string(report_.shared_frames[at(p)][at(c)]) + ")";
    progress_(line);
    return {};
  }

  Error unconnected(const std::vector<bool>& in_tree) const {
    std::vector<int> alone;
    for (int j = 0; j < n_; ++j)
      if (!in_tree[at(j)] && !excluded(j)) alone.push_back(j);
    std::string names;
    for (std::size_t k = 0; k < alone.size(); ++k)
      names += (k ? ", " : "") + quoted(name(alone[k]));
    const int j0 = alone.front();
    return make_error(
        ErrorCode::kInvalidInput,
        std::string(alone.size() == 1 ? "camera " : "cameras ") + names +
            " never saw the board in a frame that a camera connected to '" + name(root_) +
            "' saw too (camera '" + name(j0) + "' has " + std::to_string(pose_[at(j0)].size()) +
            " views, none shared): their views do not overlap the rig's; record the board "
            "where they and a neighbour see it at once");
  }

  // Board poses (root <- board), from the view with the most corners of each frame.
  void initial_board_poses() {
    std::map<std::int64_t, std::pair<int, int>> best;  // frame -> (corners, camera)
    for (int c = 0; c < n_; ++c)
      for (const auto& [frame, p] : pose_[at(c)]) {
        const int corners = static_cast<int>(p.second->ids.size());
        auto it = best.find(frame);
        if (it == best.end() || corners > it->second.first) best[frame] = {corners, c};
      }
    for (const auto& [frame, b] : best) {
      frame_index_[frame] = static_cast<int>(frames_.size());
      frames_.push_back(frame);
      Rigid pose = compose(inverse(extrinsic_[at(b.second)]), pose_[at(b.second)].at(frame).first);
      board_p_.emplace_back();
      to_params(pose, board_p_.back().data());
    }
  }

  // 4. The bundle adjustment's parameters and observations.
  void collect_observations() {
    cam_p_.resize(at(n_));
    intr_.resize(at(n_));
    for (int c = 0; c < n_; ++c) {
      to_params(extrinsic_[at(c)], cam_p_[at(c)].data());
      const cv::Matx33d& k = K_[at(c)];
      const cv::Mat& d = D_[at(c)];
      if (d.empty()) continue;  // excluded
      intr_[at(c)] = {k(0, 0),         k(1, 1),         k(0, 2),
                      k(1, 2),         d.at<double>(0), d.at<double>(1),
                      d.at<double>(2), d.at<double>(3), d.at<double>(4)};
    }
    for (int c = 0; c < n_; ++c)
      for (const auto& [frame, p] : pose_[at(c)]) {
        const BoardView& v = *p.second;
        for (std::size_t k = 0; k < v.ids.size(); ++k) {
          Observation o;
          o.camera = c;
          o.frame = frame_index_.at(frame);
          o.recorded = frame;
          o.corner = v.ids[k];
          o.u = v.pixels[k][0];
          o.v = v.pixels[k][1];
          board_.corner_position(v.ids[k], o.X, o.Y);
          obs_.push_back(o);
        }
      }
    report_.initial_rms_px = rms_of();
    progress_("bundle adjustment: " + std::to_string(n_) + " cameras, " +
              std::to_string(frames_.size()) + " board poses, " + std::to_string(obs_.size()) +
              " corner observations, initial rms " + fmt(report_.initial_rms_px) + " px");
    // Distortion coefficients held at 0 (intr: fx fy cx cy k1 k2 p1 p2 k3).
    if (opt_.distortion != DistortionModel::kK1K2P1P2K3) fixed_coefficients_.push_back(8);
    if (opt_.distortion == DistortionModel::kK1K2) fixed_coefficients_ = {6, 7, 8};
    for (int c = 0; c < n_ && opt_.intrinsics == IntrinsicsMode::kSolve; ++c)
      for (int k : fixed_coefficients_) intr_[at(c)][static_cast<std::size_t>(k)] = 0;
  }

  double residual_of(const Observation& o) const {
    const ReprojectionError e{o.u, o.v, o.X, o.Y};
    double r[2];
    e(cam_p_[at(o.camera)].data(), intr_[at(o.camera)].data(),
      board_p_[static_cast<std::size_t>(o.frame)].data(), r);
    return std::sqrt(r[0] * r[0] + r[1] * r[1]);
  }
  double rms_of() const {
    double s = 0;
    std::size_t m = 0;
    for (const Observation& o : obs_) {
      if (!o.inlier) continue;
      const double e = residual_of(o);
      s += e * e;
      ++m;
    }
    return m ? std::sqrt(s / m) : 0.0;
  }

  Status adjust(const std::string& pass) {
    ceres::Problem problem;
    for (const Observation& o : obs_) {
      if (!o.inlier) continue;
      auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 9, 6>(
          new ReprojectionError{o.u, o.v, o.X, o.Y});
      problem.AddResidualBlock(cost, new ceres::HuberLoss(1.0), cam_p_[at(o.camera)].data(),
                               intr_[at(o.camera)].data(),
                               board_p_[static_cast<std::size_t>(o.frame)].data());
    }
    for (int c = 0; c < n_; ++c) {
      if (!problem.HasParameterBlock(cam_p_[at(c)].data())) continue;
      if (c == root_) problem.SetParameterBlockConstant(cam_p_[at(c)].data());
      if (opt_.intrinsics == IntrinsicsMode::kFixed) {
        problem.SetParameterBlockConstant(intr_[at(c)].data());
      } else if (!fixed_coefficients_.empty()) {
        problem.SetManifold(intr_[at(c)].data(), new ceres::SubsetManifold(9, fixed_coefficients_));
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    so.num_threads = std::max(1, opt_.threads);
    so.logging_type = ceres::SILENT;
    IterationReporter reporter(progress_, obs_.size(), pass);
    so.callbacks.push_back(&reporter);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    report_.iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable())
      return make_error(ErrorCode::kInternal, "bundle adjustment failed: " + summary.message);
    return {};
  }

  // board-on-floor: the board lying still on the floor around the chosen frame is one pose (its
  // frames' observations all constrain it; a single grazing view of a floor board is weak). The
  // still frames are found from the first adjustment's poses (single views are too noisy).
  bool merge_floor_board() {
    floor_frame_ = opt_.origin.frame;
    if (opt_.origin.kind != WorldOrigin::Kind::kBoardOnFloor || frames_.empty()) return false;
    if (floor_frame_ < 0) floor_frame_ = frames_.front();
    auto it = frame_index_.find(floor_frame_);
    if (it == frame_index_.end()) return false;
    const std::size_t here = static_cast<std::size_t>(it->second);
    const Rigid ref = from_params(board_p_[here].data());
    auto still = [&](std::size_t k) {
      const Rigid p = from_params(board_p_[k].data());
      return cv::norm(p.t - ref.t) < 50 && angle_between(p.R, ref.R) < M_PI / 180;
    };
    std::size_t lo = here, hi = here;
    while (lo > 0 && still(lo - 1)) --lo;
    while (hi + 1 < frames_.size() && still(hi + 1)) ++hi;
    for (std::size_t k = lo; k <= hi; ++k) frame_index_[frames_[k]] = static_cast<int>(here);
    for (Observation& o : obs_)
      if (o.frame >= static_cast<int>(lo) && o.frame <= static_cast<int>(hi))
        o.frame = static_cast<int>(here);
    if (hi == lo) return false;
    progress_("world: the board lies still on the floor in frames " + std::to_string(frames_[lo]) +
              " to " + std::to_string(frames_[hi]) + ": one board pose");
    return true;
  }

  void count_board_poses() {
    std::set<int> distinct;
    for (const Observation& o : obs_) distinct.insert(o.frame);
    report_.board_poses = static_cast<int>(distinct.size());
  }

  // Outliers: corners far beyond the spread of the rest (median absolute deviation; at least
  // outlier_px), then whole views whose corners are all a little off (a blurred or grazing view
  // biases every corner the same way, which no single residual shows). Returns the corners
  // dropped.
  int reject_outliers() {
    std::vector<double> errors;
    for (const Observation& o : obs_) errors.push_back(residual_of(o));
    const double threshold = std::max(opt_.outlier_px, 5.0 * 1.4826 * median_of(errors));
    int dropped = 0;
    for (std::size_t k = 0; k < obs_.size(); ++k) {
      if (errors[k] > threshold) {
        obs_[k].inlier = false;
        ++dropped;
        report_.outliers.push_back({obs_[k].camera, obs_[k].recorded, obs_[k].corner, errors[k]});
      }
    }
    std::map<std::pair<int, std::int64_t>, std::pair<double, int>> per_view;  // (camera, frame)
    for (std::size_t k = 0; k < obs_.size(); ++k) {
      if (!obs_[k].inlier) continue;
      auto& v = per_view[{obs_[k].camera, obs_[k].recorded}];
      v.first += errors[k] * errors[k];
      ++v.second;
    }
    std::vector<double> view_rms;
    for (const auto& [key, v] : per_view) view_rms.push_back(std::sqrt(v.first / v.second));
    if (view_rms.empty()) return dropped;
    const double view_threshold = std::max(0.5 * threshold, 3.0 * median_of(view_rms));
    int dropped_views = 0;
    for (const auto& [key, v] : per_view) {
      if (std::sqrt(v.first / v.second) <= view_threshold) continue;
      ++dropped_views;
      for (std::size_t k = 0; k < obs_.size(); ++k) {
        if (!obs_[k].inlier || obs_[k].camera != key.first || obs_[k].recorded != key.second)
          continue;
        obs_[k].inlier = false;
        ++dropped;
        report_.outliers.push_back({obs_[k].camera, obs_[k].recorded, obs_[k].corner, errors[k]});
      }
    }
    report_.outlier_views = dropped_views;
    if (dropped > 0)
      progress_("bundle adjustment: " + std::to_string(dropped) + " outlier corners (above " +
                fmt(threshold) + " px, or in " + std::to_string(dropped_views) +
                " views with rms above " + fmt(view_threshold) + " px) dropped; adjusting again");
    return dropped;
  }

  // Per-camera statistics over the final inliers.
  void camera_statistics() {
    std::vector<double> sum2(at(n_), 0);
    std::vector<std::set<std::int64_t>> used_frames(at(n_));
    for (const Observation& o : obs_) {
      CameraReport& r = report_.cameras[at(o.camera)];
      const double e = residual_of(o);
      if (!o.inlier) {
        ++r.outliers;
        continue;
      }
      ++r.corners_used;
      sum2[at(o.camera)] += e * e;
      r.max_px = std::max(r.max_px, e);
      used_frames[at(o.camera)].insert(o.recorded);
      r.corners.push_back({o.u, o.v, e});
    }
    for (int c = 0; c < n_; ++c) {
      CameraReport& r = report_.cameras[at(c)];
      r.frames_used = static_cast<int>(used_frames[at(c)].size());
      r.rms_px = r.corners_used ? std::sqrt(sum2[at(c)] / r.corners_used) : 0;
    }
  }

  // 5. The expected precision of each camera's pose: the marginal covariance of the camera
  // parameters (the board poses eliminated by their Schur complement, the root's pose held fixed
  // as in the adjustment), scaled by the residuals' variance, propagated to the camera centre
  // and to a rotation angle. Huber weights are left out: the inliers are within its 1 px.
  void estimate_precision() {
    // Free parameters per camera: its extrinsics (not the root's) and its free intrinsics.
    std::vector<int> offset(at(n_), -1), ext_count(at(n_), 0);
    std::vector<std::vector<int>> free_intr(at(n_));
    int m = 0;
    for (int c = 0; c < n_; ++c) {
      if (excluded(c)) continue;
      offset[at(c)] = m;
      ext_count[at(c)] = c == root_ ? 0 : 6;
      if (opt_.intrinsics == IntrinsicsMode::kSolve)
        for (int k = 0; k < 9; ++k)
          if (std::find(fixed_coefficients_.begin(), fixed_coefficients_.end(), k) ==
              fixed_coefficients_.end())
            free_intr[at(c)].push_back(k);
      m += ext_count[at(c)] + static_cast<int>(free_intr[at(c)].size());
    }
    if (m == 0) return;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(m, m);
    std::map<int, Eigen::Matrix<double, 6, 6>> Hbb;
    std::map<int, Eigen::MatrixXd> Hbc;
    double sse = 0;
    int rows = 0;
    for (const Observation& o : obs_) {
      if (!o.inlier) continue;
      ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 9, 6> cost(
          new ReprojectionError{o.u, o.v, o.X, o.Y});
      double r[2], jc[12], ji[18], jb[12];
      const double* params[3] = {cam_p_[at(o.camera)].data(), intr_[at(o.camera)].data(),
                                 board_p_[static_cast<std::size_t>(o.frame)].data()};
      double* jac[3] = {jc, ji, jb};
      if (!cost.Evaluate(params, r, jac)) continue;
      sse += r[0] * r[0] + r[1] * r[1];
      rows += 2;
      // This observation's camera columns (dense in the camera's free parameters).
      const int c = o.camera, base = offset[at(c)];
      const int e = ext_count[at(c)], fi = static_cast<int>(free_intr[at(c)].size());
      Eigen::Matrix<double, 2, Eigen::Dynamic> Jc(2, e + fi);
      for (int row = 0; row < 2; ++row) {
        for (int k = 0; k < e; ++k) Jc(row, k) = jc[row * 6 + k];
        for (int k = 0; k < fi; ++k) Jc(row, e + k) = ji[row * 9 + free_intr[at(c)][at(k)]];
      }
      Eigen::Matrix<double, 2, 6> Jb;
      for (int row = 0; row < 2; ++row)
        for (int k = 0; k < 6; ++k) Jb(row, k) = jb[row * 6 + k];
      S.block(base, base, e + fi, e + fi) += Jc.transpose() * Jc;
      auto [it, fresh] = Hbb.try_emplace(o.frame, Eigen::Matrix<double, 6, 6>::Zero());
      it->second += Jb.transpose() * Jb;
      auto [jt, fresh2] = Hbc.try_emplace(o.frame, Eigen::MatrixXd::Zero(6, m));
      jt->second.block(0, base, 6, e + fi) += Jb.transpose() * Jc;
      (void)fresh;
      (void)fresh2;
    }
    for (const auto& [frame, H] : Hbb) {
      const Eigen::MatrixXd& B = Hbc.at(frame);
      S -= B.transpose() * H.ldlt().solve(B);
    }
    const double dof = rows - m - 6.0 * static_cast<double>(Hbb.size());
    if (dof <= 0) return;
    const double sigma2 = sse / dof;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (S + S.transpose()));
    const Eigen::VectorXd ev = eig.eigenvalues();
    const double floor = 1e-12 * std::max(1.0, ev.maxCoeff());
    Eigen::VectorXd inv(ev.size());
    for (int k = 0; k < ev.size(); ++k) inv(k) = ev(k) > floor ? 1.0 / ev(k) : 0.0;
    const Eigen::MatrixXd cov =
        sigma2 * eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    for (int c = 0; c < n_; ++c) {
      if (excluded(c) || ext_count[at(c)] == 0) continue;
      const Eigen::Matrix<double, 6, 6> C = cov.block<6, 6>(offset[at(c)], offset[at(c)]);
      // Numerical Jacobians of the rotation (a small turn in the root frame) and of the centre
      // (-R^T t) with respect to the camera's angle-axis and translation.
      const double* p = cam_p_[at(c)].data();
      const Rigid r0 = from_params(p);
      const cv::Vec3d c0 = -(r0.R.t() * r0.t);
      Eigen::Matrix<double, 3, 6> Jrot = Eigen::Matrix<double, 3, 6>::Zero();
      Eigen::Matrix<double, 3, 6> Jcen;
      for (int k = 0; k < 6; ++k) {
        double q[6];
        std::copy(p, p + 6, q);
        const double h = 1e-6 * std::max(1.0, std::fabs(q[k]));
        q[k] += h;
        const Rigid r1 = from_params(q);
        // The small turn R0^T R1 as a vector (its skew part: cv::Rodrigues rounds turns under
        // 1e-5 rad to 0), in the camera's own axes: the same angle.
        const cv::Matx33d M = r0.R.t() * r1.R;
        const cv::Vec3d w(0.5 * (M(2, 1) - M(1, 2)), 0.5 * (M(0, 2) - M(2, 0)),
                          0.5 * (M(1, 0) - M(0, 1)));
        const cv::Vec3d c1 = -(r1.R.t() * r1.t);
        for (int i = 0; i < 3; ++i) {
          Jrot(i, k) = w[i] / h;
          Jcen(i, k) = (c1[i] - c0[i]) / h;
        }
      }
      CameraReport& rep = report_.cameras[at(c)];
      rep.sigma_rotation_deg =
          std::sqrt(std::max(0.0, (Jrot * C * Jrot.transpose()).trace())) * 180 / M_PI;
      rep.sigma_centre_mm = std::sqrt(std::max(0.0, (Jcen * C * Jcen.transpose()).trace()));
    }
  }

  // Spanning-tree edges sharing fewer than min_shared views: the cameras on the edge's far side
  // (from the root) hang on it. One sentence each, with what to record.
  void name_weak_links() {
    for (const auto& [p, c] : report_.tree) {
      const int shared = report_.shared_frames[at(p)][at(c)];
      if (shared >= opt_.min_shared) continue;
      std::vector<int> side = {c};
      for (std::size_t k = 0; k < side.size(); ++k)
        for (const auto& [pp, cc] : report_.tree)
          if (pp == side[k]) side.push_back(cc);
      std::string who;
      if (side.size() == 1) {
        who = "camera '" + name(c) + "' is tied to the rig";
      } else {
        std::string names;
        for (std::size_t k = 0; k < side.size(); ++k)
          names += (k ? ", " : "") + quoted(name(side[k]));
        who = "cameras " + names + " are tied to the rest of the rig";
      }
      report_.weak_links.push_back(
          {p, c, shared,
           who + " by only " + std::to_string(shared) + " shared view" + (shared == 1 ? "" : "s") +
               " (between '" + name(c) + "' and '" + name(p) + "'; at least " +
               std::to_string(opt_.min_shared) + " wanted): hold the board where " + name(c) +
               " and " + name(p) + " both see it"});
    }
  }

  // 6. The world frame.
  Status choose_world() {
    std::int64_t frame =
        opt_.origin.kind == WorldOrigin::Kind::kBoardOnFloor ? floor_frame_ : opt_.origin.frame;
    if (frame < 0) {
      if (opt_.origin.kind == WorldOrigin::Kind::kFrame) {
        int most = -1;
        for (std::int64_t f : frames_) {
          int seen = 0;
          for (int c = 0; c < n_; ++c) seen += pose_[at(c)].count(f) ? 1 : 0;
          if (seen > most) {
            most = seen;
            frame = f;
          }
        }
      } else {
        frame = frames_.front();
      }
    }
    auto it = frame_index_.find(frame);
    if (it == frame_index_.end()) {
      return make_error(ErrorCode::kInvalidInput,
                        "--origin: the board was not seen well in frame " + std::to_string(frame) +
                            " (it was in " + std::to_string(frames_.size()) + " frames, from " +
                            std::to_string(frames_.front()) + " to " +
                            std::to_string(frames_.back()) + ")");
    }
    report_.world_frame = frame;
    const Rigid b = from_params(board_p_[static_cast<std::size_t>(it->second)].data());
    // World axes in board axes: x, -y, -z (z out of the printed face).
    const cv::Matx33d F(1, 0, 0, 0, -1, 0, 0, 0, -1);
    world_from_root_.R = F * b.R.t();
    if (opt_.origin.kind == WorldOrigin::Kind::kFrame) {
      world_from_root_.t = -(world_from_root_.R * b.t);
      report_.world = "the board of frame " + std::to_string(frame) +
                      ": origin at its outer top-left corner, x along its columns, z out of its "
                      "face";
    } else {
      const cv::Vec3d centre_board(0.5 * board_.width_mm(), 0.5 * board_.height_mm(), 0);
      world_from_root_.t = -(world_from_root_.R * (b.R * centre_board + b.t));
      report_.world = "the floor under the board of frame " + std::to_string(frame) +
                      ": z up, origin at the board's centre, x along its columns";
    }
    return {};
  }

  SolveResult result() {
    SolveResult out;
    const Rigid root_from_world = inverse(world_from_root_);
    for (int c = 0; c < n_; ++c) {
      Camera cam = in_[at(c)].camera;
      if (!excluded(c)) {
        const auto& p = intr_[at(c)];
        cam.K = {{{p[0], 0, p[2]}, {0, p[1], p[3]}, {0, 0, 1}}};
        cam.dist = {p[4], p[5], p[6], p[7], p[8]};
        const Rigid e = compose(from_params(cam_p_[at(c)].data()), root_from_world);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) cam.R[i][j] = e.R(i, j);
          cam.t[i] = e.t[i];
        }
      }
      out.cameras.push_back(cam);
    }
    out.report = std::move(report_);
    return out;
  }

  const std::vector<CameraViews>& in_;
  const CharucoBoardSpec& board_;
  const SolveOptions& opt_;
  const Progress progress_;
  const int n_;
  SolveReport report_;
  std::vector<std::vector<BoardView>> usable_;
  std::vector<cv::Matx33d> K_;
  std::vector<cv::Mat> D_;
  std::vector<std::map<std::int64_t, std::pair<Rigid, const BoardView*>>> pose_;
  int root_ = 0;
  std::vector<Rigid> extrinsic_;
  std::map<std::int64_t, int> frame_index_;
  std::vector<std::int64_t> frames_;
  std::vector<std::array<double, 6>> board_p_, cam_p_;
  std::vector<std::array<double, 9>> intr_;
  std::vector<Observation> obs_;
  std::vector<int> fixed_coefficients_;
  std::int64_t floor_frame_ = -1;
  Rigid world_from_root_;
};

}  // namespace

Result<SolveResult> solve_rig(const std::vector<CameraViews>& input, const CharucoBoardSpec& board,
                              const SolveOptions& options) {
  return RigSolver(input, board, options).run();
}

}  // namespace mvpd::calib
