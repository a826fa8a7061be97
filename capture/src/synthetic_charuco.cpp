#include "mvpd/capture/synthetic_charuco.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "mvpd/base/clock.hpp"

namespace mvpd::capture {

namespace {

constexpr double kPi = 3.14159265358979323846;

// As in synthetic.cpp: map mt19937_64's (standard-specified) raw bits ourselves, so that the
// scene is identical across standard libraries.
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

calib::Vec3 sub(const calib::Vec3& a, const calib::Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const calib::Vec3& a, const calib::Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
calib::Vec3 cross(const calib::Vec3& a, const calib::Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
calib::Vec3 normalized(const calib::Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}

calib::Mat3 from_rodrigues(const calib::Vec3& r) {
  cv::Matx33d m;
  cv::Rodrigues(cv::Vec3d(r[0], r[1], r[2]), m);
  calib::Mat3 out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[i][j] = m(i, j);
  return out;
}
calib::Vec3 to_rodrigues(const calib::Mat3& m) {
  cv::Matx33d c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c(i, j) = m[i][j];
  cv::Vec3d r;
  cv::Rodrigues(c, r);
  return {r[0], r[1], r[2]};
}

// Rotation by `angle` about unit `axis` applied to v (Rodrigues' formula).
calib::Vec3 rotate(const calib::Vec3& v, const calib::Vec3& axis, double angle) {
  const calib::Vec3 c = cross(axis, v);
  const double d = dot(axis, v), co = std::cos(angle), si = std::sin(angle);
  return {v[0] * co + c[0] * si + axis[0] * d * (1 - co),
          v[1] * co + c[1] * si + axis[1] * d * (1 - co),
          v[2] * co + c[2] * si + axis[2] * d * (1 - co)};
}

bool sees(const calib::Camera& cam, const calib::Vec3& p, double margin) {
  const calib::Vec3 xc = calib::multiply(cam.R, p);
  if (xc[2] + cam.t[2] < 300) return false;
  const calib::Vec2 uv = calib::project_point(cam, p);
  return uv[0] > margin * cam.width && uv[0] < (1 - margin) * cam.width &&
         uv[1] > margin * cam.height && uv[1] < (1 - margin) * cam.height;
}

}  // namespace

Result<std::shared_ptr<CharucoScene>> CharucoScene::create(const calib::CharucoBoardSpec& board,
                                                           std::string board_path,
                                                           std::vector<calib::Camera> cameras,
                                                           std::uint64_t seed, double fps,
                                                           int floor_frames) {
  const auto problems = calib::board_problems(board);
  if (!problems.empty())
    return make_error(ErrorCode::kInvalidInput, board_path + ": " + problems.front().message);
  if (cameras.empty())
    return make_error(ErrorCode::kInvalidInput, "a charuco scene needs at least one camera");
  for (const auto& c : cameras)
    if (c.width <= 0 || c.height <= 0 || !(c.fx() > 0))
      return make_error(ErrorCode::kInvalidInput,
                        "camera '" + c.name + "': the charuco scene needs a calibrated image size");
  std::shared_ptr<CharucoScene> s(new CharucoScene());
  s->board_ = board;
  s->board_path_ = std::move(board_path);
  s->cameras_ = std::move(cameras);
  s->seed_ = seed;
  s->floor_frames_ = std::max(0, floor_frames);
  s->fps_ = fps > 0 ? fps : 30.0;
  s->period_ns_ = static_cast<std::int64_t>(1e9 / s->fps_);
  // The capture volume: around the point closest to every optical axis (least squares), as
  // far out as a third of the cameras' mean distance to it (a sixth vertically).
  {
    cv::Matx33d A = cv::Matx33d::zeros();
    cv::Vec3d b(0, 0, 0);
    for (const auto& c : s->cameras_) {
      const calib::Vec3 d = c.viewing_direction(), C = c.center();
      const cv::Vec3d dv(d[0], d[1], d[2]), Cv(C[0], C[1], C[2]);
      const cv::Matx33d P = cv::Matx33d::eye() - dv * dv.t();
      A += P;
      b += P * Cv;
    }
    calib::Vec3 centre;
    if (s->cameras_.size() >= 2 && std::fabs(cv::determinant(A)) > 1e-9) {
      const cv::Vec3d x = A.solve(b, cv::DECOMP_SVD);
      centre = {x[0], x[1], x[2]};
    } else {
      const calib::Vec3 d = s->cameras_[0].viewing_direction(), C = s->cameras_[0].center();
      centre = {C[0] + 2000 * d[0], C[1] + 2000 * d[1], C[2] + 2000 * d[2]};
    }
    double dist = 0;
    for (const auto& c : s->cameras_)
      dist += std::sqrt(dot(sub(c.center(), centre), sub(c.center(), centre)));
    dist /= static_cast<double>(s->cameras_.size());
    s->volume_centre_ = centre;
    s->volume_half_ = {dist / 3, dist / 3, dist / 6};
  }
  // Neighbouring pairs: the cameras in order of azimuth about the volume's centre (z up), each
  // with the next; the widest gap closes the ring only when it is at most 150 degrees (cameras
  // all on one side of the volume are a row, not a ring).
  {
    const int n = static_cast<int>(s->cameras_.size());
    std::vector<std::pair<double, int>> order;
    for (int i = 0; i < n; ++i) {
      const calib::Vec3 d =
          sub(s->cameras_[static_cast<std::size_t>(i)].center(), s->volume_centre_);
      order.emplace_back(std::atan2(d[1], d[0]), i);
    }
    std::sort(order.begin(), order.end());
    int widest = -1;
    double widest_gap = 0;
    for (int i = 0; i < n && n > 1; ++i) {
      const double next =
          i + 1 < n ? order[static_cast<std::size_t>(i + 1)].first : order[0].first + 2 * kPi;
      const double gap = next - order[static_cast<std::size_t>(i)].first;
      if (gap > widest_gap) {
        widest_gap = gap;
        widest = i;
      }
    }
    if (n == 2) s->pairs_.emplace_back(order[0].second, order[1].second);
    for (int i = 0; i < n && n > 2; ++i) {
      if (i == widest && widest_gap > 150 * kPi / 180) continue;
      s->pairs_.emplace_back(order[static_cast<std::size_t>(i)].second,
                             order[static_cast<std::size_t>((i + 1) % n)].second);
    }
    // The wider a pair, the fewer spots both its cameras detect the board from: its visit holds
    // the board there for more key poses (4 for neighbours 105 degrees apart or less, 6 from
    // 135): enough for 20 shared views per pair in 300 frames of 4-8 cameras.
    s->cycle_keys_ = 0;
    for (const auto& [a, b] : s->pairs_) {
      const calib::Vec3 da =
          normalized(sub(s->cameras_[static_cast<std::size_t>(a)].center(), s->volume_centre_));
      const calib::Vec3 db =
          normalized(sub(s->cameras_[static_cast<std::size_t>(b)].center(), s->volume_centre_));
      const double deg = std::acos(std::clamp(dot(da, db), -1.0, 1.0)) * 180 / kPi;
      s->pair_keys_.push_back(std::clamp(static_cast<int>(std::lround(deg / 30)) + 1, 4, 6));
      s->visit_start_.push_back(s->cycle_keys_);
      s->cycle_keys_ += kCloseUpKeys + s->pair_keys_.back();
    }
    s->cycle_keys_ = std::max(1, s->cycle_keys_);
  }

  // The printed board: whole pixels per square (so that every chessboard corner falls on a pixel
  // edge), at most 4 px/mm and 4096 px a side, in a white margin of half a square.
  const double margin = s->margin_mm();
  const double longest = std::max(board.width_mm(), board.height_mm()) + 2 * margin;
  const double target_ppmm = std::min(4.0, 4096.0 / longest);
  const int square_px = std::max(8, static_cast<int>(std::lround(board.square_mm * target_ppmm)));
  const double ppmm = square_px / board.square_mm;
  const int margin_px = static_cast<int>(std::lround(margin * ppmm));
  const calib::ArucoDictionaryInfo* dict = calib::find_aruco_dictionary(board.dictionary);
  cv::Ptr<cv::aruco::CharucoBoard> cv_board = cv::aruco::CharucoBoard::create(
      board.squares_x, board.squares_y, static_cast<float>(board.square_mm),
      static_cast<float>(board.marker_mm), cv::aruco::getPredefinedDictionary(dict->opencv_id));
  cv::Mat squares;
  cv_board->draw(cv::Size(board.squares_x * square_px, board.squares_y * square_px), squares, 0, 1);
  cv::Mat printed(squares.rows + 2 * margin_px, squares.cols + 2 * margin_px, CV_8UC1,
                  cv::Scalar(255));
  squares.copyTo(printed(cv::Rect(margin_px, margin_px, squares.cols, squares.rows)));
  // Print contrast: black ink is not 0 nor paper 255 under room light.
  printed.convertTo(printed, CV_8UC1, (215.0 - 35.0) / 255.0, 35.0);
  // The margin in whole pixels differs from margin_mm by < half a pixel: keep the true scale of
  // the squares and place the squares' origin exactly (levels store pixels_per_mm only; the
  // renderer offsets by margin_px / ppmm).
  s->levels_.clear();
  cv::Mat level = printed;
  double level_ppmm = ppmm, level_offset = 0.5;
  while (true) {
    Level l;
    l.width = level.cols;
    l.height = level.rows;
    l.pixels_per_mm = level_ppmm;
    l.pixel_offset = level_offset;
    l.gray.assign(level.data, level.data + level.total());
    s->levels_.push_back(std::move(l));
    if (level.cols < 64 || level.rows < 64) break;
    cv::Mat down;
    cv::pyrDown(level, down);
    level_ppmm *= 0.5;
    level_offset *= 0.5;
    level = down;
  }
  s->printed_margin_mm_ = margin_px / ppmm;
  return s;
}

std::int64_t CharucoScene::epoch_ns() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (epoch_ < 0) epoch_ = monotonic_ns() + period_ns_;
  return epoch_;
}

int CharucoScene::join(std::int64_t& first_index) {
  std::lock_guard<std::mutex> lock(step_mutex_);
  // A camera that (re)starts while others stream joins at the frame they are at.
  std::int64_t least = -1;
  bool any = false;
  for (std::int64_t d : done_)
    if (d != kFree) {
      least = any ? std::min(least, d) : d;
      any = true;
    }
  first_index = any ? least + 1 : 0;
  std::size_t slot = 0;
  while (slot < done_.size() && done_[slot] != kFree) ++slot;
  if (slot == done_.size()) {
    done_.push_back(kFree);
    interrupted_.push_back(false);
  }
  done_[slot] = first_index - 1;
  interrupted_[slot] = false;
  return static_cast<int>(slot);
}

void CharucoScene::leave(int slot) {
  {
    std::lock_guard<std::mutex> lock(step_mutex_);
    if (slot >= 0 && slot < static_cast<int>(done_.size()))
      done_[static_cast<std::size_t>(slot)] = kFree;
  }
  step_cv_.notify_all();
}

void CharucoScene::rendered(int slot, std::int64_t index) {
  {
    std::lock_guard<std::mutex> lock(step_mutex_);
    done_[static_cast<std::size_t>(slot)] = index;
  }
  step_cv_.notify_all();
}

bool CharucoScene::wait_rendered(int slot, std::int64_t index, std::int64_t deadline_ns) {
  std::unique_lock<std::mutex> lock(step_mutex_);
  const bool all = step_cv_.wait_until(
      lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(deadline_ns)), [&] {
        if (interrupted_[static_cast<std::size_t>(slot)]) return true;
        for (std::int64_t d : done_)
          if (d != kFree && d < index) return false;
        return true;
      });
  const bool woken = interrupted_[static_cast<std::size_t>(slot)];
  interrupted_[static_cast<std::size_t>(slot)] = false;
  return all && !woken;
}

bool CharucoScene::wait_until(int slot, std::int64_t due_ns, std::int64_t deadline_ns) {
  std::unique_lock<std::mutex> lock(step_mutex_);
  const std::int64_t until = std::min(due_ns, deadline_ns);
  step_cv_.wait_until(lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(until)),
                      [&] { return interrupted_[static_cast<std::size_t>(slot)]; });
  const bool woken = interrupted_[static_cast<std::size_t>(slot)];
  interrupted_[static_cast<std::size_t>(slot)] = false;
  return !woken && monotonic_ns() >= due_ns;
}

void CharucoScene::interrupt(int slot) {
  {
    std::lock_guard<std::mutex> lock(step_mutex_);
    if (slot >= 0 && slot < static_cast<int>(interrupted_.size()))
      interrupted_[static_cast<std::size_t>(slot)] = true;
  }
  step_cv_.notify_all();
}

CharucoScene::Key CharucoScene::oriented(const calib::Vec3& p, const calib::Vec3& normal,
                                         double roll) const {
  // Board axes: z into the board (away from the viewers), x along the columns rolled by `roll`.
  const calib::Vec3 zb = {-normal[0], -normal[1], -normal[2]};
  const calib::Vec3 any = std::fabs(zb[2]) < 0.9 ? calib::Vec3{0, 0, 1} : calib::Vec3{1, 0, 0};
  calib::Vec3 xb = normalized(cross(any, zb));
  xb = normalized(rotate(xb, zb, roll));
  const calib::Vec3 yb = cross(zb, xb);
  calib::Mat3 R;
  for (int i = 0; i < 3; ++i) {
    R[i][0] = xb[i];
    R[i][1] = yb[i];
    R[i][2] = zb[i];
  }
  // The board centre at the spot.
  const double hw = 0.5 * board_.width_mm(), hh = 0.5 * board_.height_mm();
  Key out;
  out.rotation = to_rodrigues(R);
  out.t = {p[0] - R[0][0] * hw - R[0][1] * hh, p[1] - R[1][0] * hw - R[1][1] * hh,
           p[2] - R[2][0] * hw - R[2][1] * hh};
  return out;
}

namespace {

// `normal` tilted by up to `max_deg` about a random axis in the board plane.
calib::Vec3 tilted(std::mt19937_64& rng, const calib::Vec3& normal, double max_deg) {
  const calib::Vec3 any = std::fabs(normal[2]) < 0.9 ? calib::Vec3{0, 0, 1} : calib::Vec3{1, 0, 0};
  const calib::Vec3 a1 = normalized(cross(normal, any));
  const calib::Vec3 axis = rotate(a1, normal, uniform(rng, 0, 2 * kPi));
  return normalized(rotate(normal, axis, uniform(rng, -1, 1) * max_deg * kPi / 180));
}

}  // namespace

CharucoScene::Key CharucoScene::close_up(std::mt19937_64& rng, int camera) const {
  // In front of one camera (people fill each camera's image, corners included, at strong tilts
  // for its intrinsics): the board spans 35 % to 80 % of the image width, mostly seen by this
  // camera alone.
  const calib::Camera& cam = cameras_[static_cast<std::size_t>(camera)];
  const double u = uniform(rng, 0.15, 0.85) * cam.width, v = uniform(rng, 0.15, 0.85) * cam.height;
  const double board_w = board_.width_mm();
  const double depth =
      uniform(rng, cam.fx() * board_w / (0.8 * cam.width), cam.fx() * board_w / (0.35 * cam.width));
  double pix[2] = {u, v}, xy[2];
  calib::undistort_points(cam, pix, 1, xy);
  const calib::Vec3 ray = calib::multiply(calib::transpose(cam.R), calib::Vec3{xy[0], xy[1], 1.0});
  const calib::Vec3 c = cam.center();
  const calib::Vec3 p = {c[0] + depth * ray[0], c[1] + depth * ray[1], c[2] + depth * ray[2]};
  const calib::Vec3 normal = tilted(rng, normalized(sub(c, p)), 50);
  return oriented(p, normal, uniform(rng, -kPi, kPi));
}

CharucoScene::Key CharucoScene::pair_view(std::mt19937_64& rng, int a, int b) const {
  // Somewhere between the volume's centre and the pair's side of it, turned toward the bisector
  // of the two cameras' directions (then tilted a little): a spot where both see the whole board
  // within the detector's limits. The first random spot that keeps them with a margin of 40 % is
  // taken (so the views vary; at the limits themselves the detector finds few corners); failing
  // that, the best of those tried.
  const calib::Camera& A = cameras_[static_cast<std::size_t>(a)];
  const calib::Camera& B = cameras_[static_cast<std::size_t>(b)];
  const calib::Vec3 ca = A.center(), cb = B.center();
  const calib::Vec3 mid = {0.5 * (ca[0] + cb[0]), 0.5 * (ca[1] + cb[1]), volume_centre_[2]};
  const double hw = 0.5 * board_.width_mm(), hh = 0.5 * board_.height_mm();
  const double cos_max = std::cos(kMaxObliquityDeg * kPi / 180);
  // How well a camera sees the board at `p` facing `normal`: >= 1 within both limits.
  auto quality = [&](const calib::Camera& cam, const calib::Vec3& p, const calib::Vec3& normal,
                     const Key& key) {
    const calib::Vec3 to = sub(cam.center(), p);
    const double d = std::sqrt(dot(to, to));
    const double c = dot(normal, to) / d;
    if (c <= 0) return 0.0;
    const calib::Mat3 R = from_rodrigues(key.rotation);
    for (double x : {0.0, 2 * hw})
      for (double y : {0.0, 2 * hh}) {
        const calib::Vec3 q = {key.t[0] + R[0][0] * x + R[0][1] * y,
                               key.t[1] + R[1][0] * x + R[1][1] * y,
                               key.t[2] + R[2][0] * x + R[2][1] * y};
        if (!sees(cam, q, 0.02)) return 0.0;
      }
    const double square_px = cam.fx() * board_.square_mm / d;
    return std::min({c / cos_max, square_px * c / kMinSquarePx, square_px / kMinFacingSquarePx});
  };
  Key best{};
  double best_q = -1;
  for (int attempt = 0; attempt < 128; ++attempt) {
    // 0: the volume's centre, 1: the pair's chord; wide pairs see the board best from behind the
    // centre (where their directions meet at a right angle).
    const double s = uniform(rng, -1.2, 1.0);
    calib::Vec3 p;
    for (int i = 0; i < 2; ++i)
      p[i] = volume_centre_[i] + s * (mid[i] - volume_centre_[i]) +
             uniform(rng, -0.5, 0.5) * volume_half_[i];
    p[2] = volume_centre_[2] + uniform(rng, -1, 1) * volume_half_[2];
    const calib::Vec3 na = normalized(sub(ca, p)), nb = normalized(sub(cb, p));
    const calib::Vec3 bisector = normalized({na[0] + nb[0], na[1] + nb[1], na[2] + nb[2]});
    const calib::Vec3 normal = attempt % 2 == 0 ? tilted(rng, bisector, 20) : bisector;
    const Key key = oriented(p, normal, uniform(rng, -kPi, kPi));
    const double q = std::min(quality(A, p, normal, key), quality(B, p, normal, key));
    if (q >= 1.4) return key;
    if (q > best_q) {
      best_q = q;
      best = key;
    }
  }
  return best;
}

CharucoScene::Key CharucoScene::key(std::int64_t k) const {
  std::mt19937_64 rng(seed_ * 1000003ULL + static_cast<std::uint64_t>(k) * 7919ULL + 17);
  const int n = static_cast<int>(cameras_.size());
  const int P = static_cast<int>(pairs_.size());
  if (P == 0) return close_up(rng, static_cast<int>(k % n));
  // Visits of the pairs in turn: kCloseUpKeys close-ups of one of the pair's cameras
  // (alternately the first and the second; the frames between them are close-ups too), then the
  // pair's key poses where both see the board.
  const std::int64_t cycle = k / cycle_keys_;
  const int in_cycle = static_cast<int>(k % cycle_keys_);
  int p = P - 1;
  while (visit_start_[static_cast<std::size_t>(p)] > in_cycle) --p;
  const int step = in_cycle - visit_start_[static_cast<std::size_t>(p)];
  const auto& [a, b] = pairs_[static_cast<std::size_t>(p)];
  if (step < kCloseUpKeys) return close_up(rng, cycle % 2 == 0 ? a : b);
  return pair_view(rng, a, b);
}

CharucoScene::Key CharucoScene::floor_key() const {
  // Board axes in the world: x along x, y against y, z (into the board) down: the printed face
  // up, as WorldOrigin::kBoardOnFloor reads it. The centre at the origin.
  const calib::Mat3 R = {{{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}};
  const double hw = 0.5 * board_.width_mm(), hh = 0.5 * board_.height_mm();
  Key out;
  out.rotation = to_rodrigues(R);
  out.t = {-hw, hh, 0};
  return out;
}

void CharucoScene::pose(std::int64_t index, calib::Mat3& R, calib::Vec3& t) const {
  if (index < 0) index = 0;
  const std::int64_t k = index / kKeyInterval;
  double a = static_cast<double>(index % kKeyInterval) / kKeyInterval;
  // The board on the floor, then picked up toward the next key pose.
  if (index < floor_frames_) a = 0;
  const bool from_floor = k * kKeyInterval < floor_frames_;
  const double w = a * a * (3 - 2 * a);  // smoothstep: the board slows at its key poses
  const Key k0 = from_floor ? floor_key() : key(k), k1 = key(k + 1);
  const calib::Mat3 R0 = from_rodrigues(k0.rotation), R1 = from_rodrigues(k1.rotation);
  const calib::Vec3 rel = to_rodrigues(calib::multiply(R1, calib::transpose(R0)));
  R = calib::multiply(from_rodrigues({rel[0] * w, rel[1] * w, rel[2] * w}), R0);
  for (int i = 0; i < 3; ++i) t[i] = k0.t[i] + w * (k1.t[i] - k0.t[i]);
  // Keep the board centre on the straight line between the key centres (t is the corner).
  const double hw = 0.5 * board_.width_mm(), hh = 0.5 * board_.height_mm();
  calib::Vec3 c0, c1;
  for (int i = 0; i < 3; ++i) {
    c0[i] = k0.t[i] + R0[i][0] * hw + R0[i][1] * hh;
    c1[i] = k1.t[i] + R1[i][0] * hw + R1[i][1] * hh;
  }
  for (int i = 0; i < 3; ++i) t[i] = c0[i] + w * (c1[i] - c0[i]) - R[i][0] * hw - R[i][1] * hh;
}

CharucoSource::CharucoSource(std::string name, int camera_index, const CameraOptions& camera,
                             std::shared_ptr<CharucoScene> scene)
    : Source(std::move(name), camera_index), camera_(camera), scene_(std::move(scene)) {}

CharucoSource::~CharucoSource() {
  close();
}

Status CharucoSource::do_open() {
  const auto& cal = camera_.calibration;
  const int w = camera_.source.width > 0 ? camera_.source.width : cal.width;
  const int h = camera_.source.height > 0 ? camera_.source.height : cal.height;
  if (w <= 0 || h <= 0 || w > 16384 || h > 16384)
    return error(ErrorCode::kInvalidInput, "synthetic camera needs a positive image size");
  calib_ = cal;
  if (cal.width > 0 && cal.height > 0 && (cal.width != w || cal.height != h)) {
    const double sx = static_cast<double>(w) / cal.width, sy = static_cast<double>(h) / cal.height;
    calib_.K[0][0] *= sx;
    calib_.K[0][1] *= sx;
    calib_.K[0][2] *= sx;
    calib_.K[1][1] *= sy;
    calib_.K[1][2] *= sy;
  }
  calib_.width = w;
  calib_.height = h;
  PixelFormat format = PixelFormat::kBgr8;
  if (!camera_.source.pixel_format.empty()) {
    auto f = parse_pixel_format(camera_.source.pixel_format);
    if (!f.ok()) return error(ErrorCode::kInvalidInput, f.error().message);
    if (*f == PixelFormat::kGray8) {
      format = PixelFormat::kGray8;
    } else if (*f != PixelFormat::kBgr8 && *f != PixelFormat::kRgb8) {
      return error(ErrorCode::kInvalidInput,
                   "synthetic cameras render colour (rgb24, bgr8) or mono8, not " +
                       camera_.source.pixel_format);
    }
  }
  geometry_ = {w, h, format, scene_->fps()};
  const std::size_t n = static_cast<std::size_t>(w) * h;
  // The viewing ray of every pixel centre, distortion removed: computed once (Newton per pixel).
  rays_.resize(2 * n);
  std::vector<double> pix(2 * static_cast<std::size_t>(w)), xy(2 * static_cast<std::size_t>(w));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      pix[2 * x] = x;
      pix[2 * x + 1] = y;
    }
    calib::undistort_points(calib_, pix.data(), static_cast<std::size_t>(w), xy.data());
    for (int x = 0; x < 2 * w; ++x)
      rays_[2 * static_cast<std::size_t>(y) * w + x] = static_cast<float>(xy[x]);
  }
  // Background: a soft grey gradient with low-frequency blotches (walls, floor), no edges that
  // look like markers.
  cv::Mat bg(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    auto* row = bg.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const double v =
          110 + 40.0 * y / h +
          12 * std::sin(x * 0.011 + camera_index()) * std::cos(y * 0.017 + 0.5 * camera_index());
      row[x] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
    }
  }
  background_.assign(bg.data, bg.data + n);
  map_x_.resize(n);
  map_y_.resize(n);
  gray_.resize(n);
  pool_ = BufferPool::create(pool_size_, n * static_cast<std::size_t>(bytes_per_pixel(format)));
  return {};
}

void CharucoSource::render(std::int64_t index, std::uint8_t* out) {
  const int w = geometry_.width, h = geometry_.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  cv::Mat gray(h, w, CV_8UC1, gray_.data());
  std::memcpy(gray_.data(), background_.data(), n);

  // Board -> camera: x_cam = Rc (Rb X + tb) + tc.
  calib::Mat3 Rb;
  calib::Vec3 tb;
  scene_->pose(index, Rb, tb);
  const calib::Mat3 Rcb = calib::multiply(calib_.R, Rb);
  calib::Vec3 tcb = calib::multiply(calib_.R, tb);
  for (int i = 0; i < 3; ++i) tcb[i] += calib_.t[i];
  // The front face (z_board pointing away from the camera) is the printed one.
  const calib::Vec3 zb = {Rcb[0][2], Rcb[1][2], Rcb[2][2]};
  const bool front = dot(zb, tcb) > 0;
  const calib::Vec3 centre_board = {0.5 * scene_->board().width_mm(),
                                    0.5 * scene_->board().height_mm(), 0};
  const double zc = dot({Rcb[2][0], Rcb[2][1], Rcb[2][2]}, centre_board) + tcb[2];
  if (front && zc > 100) {
    // Rays (x, y, 1) meet the plane where (u, v, 1) ~ H^-1 (x, y, 1), H = [r1 r2 t].
    cv::Matx33d H(Rcb[0][0], Rcb[0][1], tcb[0], Rcb[1][0], Rcb[1][1], tcb[1], Rcb[2][0], Rcb[2][1],
                  tcb[2]);
    const cv::Matx33d Hi = H.inv();
    // A level no more than twice as fine as the board's projected scale (px per mm).
    const double scale = calib_.fx() / zc;
    const auto& levels = scene_->levels();
    std::size_t li = 0;
    while (li + 1 < levels.size() && levels[li].pixels_per_mm > 2 * scale) ++li;
    const auto& L = levels[li];
    const double ppmm = L.pixels_per_mm, pixel_offset = L.pixel_offset;
    const double off = scene_->printed_margin_mm();
    for (std::size_t i = 0; i < n; ++i) {
      const double x = rays_[2 * i], y = rays_[2 * i + 1];
      const double q2 = Hi(2, 0) * x + Hi(2, 1) * y + Hi(2, 2);
      if (!(q2 > 0)) {  // the plane behind the camera along this ray
        map_x_[i] = map_y_[i] = -1e6f;
        continue;
      }
      const double u = (Hi(0, 0) * x + Hi(0, 1) * y + Hi(0, 2)) / q2;
      const double v = (Hi(1, 0) * x + Hi(1, 1) * y + Hi(1, 2)) / q2;
      map_x_[i] = static_cast<float>((u + off) * ppmm - pixel_offset);
      map_y_[i] = static_cast<float>((v + off) * ppmm - pixel_offset);
    }
    cv::Mat level(L.height, L.width, CV_8UC1, const_cast<std::uint8_t*>(L.gray.data()));
    cv::Mat mx(h, w, CV_32FC1, map_x_.data()), my(h, w, CV_32FC1, map_y_.data());
    cv::remap(level, gray, mx, my, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  }
  // Optics and sensor: a little defocus blur, then noise (deterministic per camera and frame).
  cv::GaussianBlur(gray, gray, cv::Size(0, 0), 0.7);
  cv::Mat noise(h, w, CV_16SC1);
  cv::RNG rng(scene_->seed() * 2654435761ULL + static_cast<std::uint64_t>(index) * 40503ULL +
              static_cast<std::uint64_t>(camera_index()) * 977ULL + 1);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  cv::Mat noisy;
  gray.convertTo(noisy, CV_16SC1);
  noisy += noise;
  if (geometry_.format == PixelFormat::kGray8) {
    cv::Mat o(h, w, CV_8UC1, out);
    noisy.convertTo(o, CV_8UC1);
  } else {
    noisy.convertTo(gray, CV_8UC1);
    cv::Mat o(h, w, CV_8UC3, out);
    cv::cvtColor(gray, o, cv::COLOR_GRAY2BGR);
  }
}

Status CharucoSource::do_start() {
  slot_ = scene_->join(next_index_);
  have_pending_ = false;
  return {};
}

void CharucoSource::interrupt() {
  scene_->interrupt(slot_);
}

// Lockstep and lossless (file comment): frame k is rendered once it is due (epoch + k * period),
// then handed on once every streaming camera of the scene has rendered it too. A camera that
// falls behind delays the others instead of skipping frames; nothing counts as a drop.
Result<Frame> CharucoSource::do_next(int timeout_ms) {
  const std::int64_t epoch = scene_->epoch_ns();
  const std::int64_t period = scene_->period_ns();
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(timeout_ms) * 1000000;
  if (!have_pending_) {
    const std::int64_t due = epoch + next_index_ * period;
    if (monotonic_ns() < due && !scene_->wait_until(slot_, due, deadline))
      return error(ErrorCode::kTimeout, "next frame not due yet");
    Frame frame;
    frame.buffer = pool_->acquire();
    // Every buffer held downstream: the frame waits (the scene waits with it), nothing is lost.
    if (!frame.buffer) return error(ErrorCode::kTimeout, "no free frame buffer yet");
    render(next_index_, frame.buffer.data());
    frame.width = geometry_.width;
    frame.height = geometry_.height;
    frame.stride = geometry_.width * bytes_per_pixel(geometry_.format);
    frame.format = geometry_.format;
    frame.seq = static_cast<std::uint64_t>(next_index_);
    frame.device_ts_ns = epoch + next_index_ * period;
    frame.host_ts_ns = frame.device_ts_ns;
    frame.scene_index = next_index_;
    pending_ = std::move(frame);
    have_pending_ = true;
    scene_->rendered(slot_, next_index_);
  }
  if (!scene_->wait_rendered(slot_, next_index_, deadline))
    return error(ErrorCode::kTimeout, "waiting for the scene's other cameras");
  have_pending_ = false;
  ++next_index_;
  return std::move(pending_);
}

void CharucoSource::do_stop() {
  scene_->leave(slot_);
  slot_ = -1;
  have_pending_ = false;
  pending_ = Frame{};
}

void CharucoSource::do_close() {
  pending_ = Frame{};
  pool_.reset();
}

}  // namespace mvpd::capture
