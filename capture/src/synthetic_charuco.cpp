#include "mvpd/capture/synthetic_charuco.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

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
    return make_error(ErrorCode::kInvalidInput, board_path + ": " + problems.front());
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

CharucoScene::Key CharucoScene::key(std::int64_t k) const {
  std::mt19937_64 rng(seed_ * 1000003ULL + static_cast<std::uint64_t>(k) * 7919ULL + 17);
  const std::size_t n = cameras_.size();
  calib::Vec3 p, normal;
  double max_tilt_deg = 30;
  if (uniform(rng, 0, 1) < 0.5 || n == 1) {
    // A close-up in front of one camera (people fill each camera's image, corners included, at
    // strong tilts for its intrinsics): the board spans 35 % to 80 % of the image width, mostly
    // seen by this camera alone.
    const calib::Camera& cam = cameras_[static_cast<std::size_t>(rng() % n)];
    const double u = uniform(rng, 0.15, 0.85) * cam.width,
                 v = uniform(rng, 0.15, 0.85) * cam.height;
    const double board_w = board_.width_mm();
    const double depth = uniform(rng, cam.fx() * board_w / (0.8 * cam.width),
                                 cam.fx() * board_w / (0.35 * cam.width));
    double pix[2] = {u, v}, xy[2];
    calib::undistort_points(cam, pix, 1, xy);
    const calib::Vec3 ray =
        calib::multiply(calib::transpose(cam.R), calib::Vec3{xy[0], xy[1], 1.0});
    const calib::Vec3 c = cam.center();
    p = {c[0] + depth * ray[0], c[1] + depth * ray[1], c[2] + depth * ray[2]};
    normal = normalized(sub(c, p));
    max_tilt_deg = 50;
  } else {
    // Somewhere in the capture volume, turned toward two cameras that see the spot (or one).
    for (int attempt = 0;; ++attempt) {
      for (int i = 0; i < 3; ++i) p[i] = volume_centre_[i] + uniform(rng, -1, 1) * volume_half_[i];
      std::vector<const calib::Camera*> viewers;
      for (const auto& o : cameras_)
        if (sees(o, p, 0.15)) viewers.push_back(&o);
      if (viewers.empty() && attempt < 20) continue;
      if (viewers.empty()) viewers.push_back(&cameras_[static_cast<std::size_t>(rng() % n)]);
      const std::size_t a = static_cast<std::size_t>(rng() % viewers.size());
      normal = normalized(sub(viewers[a]->center(), p));
      if (viewers.size() > 1) {
        std::size_t b = static_cast<std::size_t>(rng() % (viewers.size() - 1));
        if (b >= a) ++b;
        const calib::Vec3 n2 = normalized(sub(viewers[b]->center(), p));
        normal = normalized({normal[0] + n2[0], normal[1] + n2[1], normal[2] + n2[2]});
      }
      break;
    }
  }
  // Tilt about a random axis in the board plane.
  calib::Vec3 any = std::fabs(normal[2]) < 0.9 ? calib::Vec3{0, 0, 1} : calib::Vec3{1, 0, 0};
  calib::Vec3 a1 = normalized(cross(normal, any));
  const double phi = uniform(rng, 0, 2 * kPi);
  const calib::Vec3 axis = rotate(a1, normal, phi);
  normal = normalized(rotate(normal, axis, uniform(rng, -1, 1) * max_tilt_deg * kPi / 180));
  // Board axes: z into the board (away from the viewers), x along the columns rolled at random.
  const calib::Vec3 zb = {-normal[0], -normal[1], -normal[2]};
  any = std::fabs(zb[2]) < 0.9 ? calib::Vec3{0, 0, 1} : calib::Vec3{1, 0, 0};
  calib::Vec3 xb = normalized(cross(any, zb));
  xb = normalized(rotate(xb, zb, uniform(rng, -kPi, kPi)));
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

CharucoSource::CharucoSource(std::string name, int camera_index, const config::CameraConfig& camera,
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
  pacer_.start(scene_->epoch_ns(), scene_->period_ns());
  return {};
}

void CharucoSource::interrupt() {
  pacer_.interrupt();
}

// Paced like every synthetic camera (FramePacer): frame k is due at epoch + k * period;
// a camera that fell behind skips to the current frame and counts the skipped ones as drops.
Result<Frame> CharucoSource::do_next(int timeout_ms) {
  const std::int64_t epoch = scene_->epoch_ns();
  const std::int64_t period = scene_->period_ns();
  auto due = pacer_.next(epoch, period, timeout_ms, counters_.drops);
  if (!due.ok()) return error(due.error().code, due.error().message);
  const std::int64_t index = *due;
  Frame frame;
  frame.buffer = pool_->acquire();
  if (!frame.buffer) {
    counters_.drops.fetch_add(1, std::memory_order_relaxed);
    return error(ErrorCode::kIo, "no free frame buffer (consumer too slow)");
  }
  render(index, frame.buffer.data());
  frame.width = geometry_.width;
  frame.height = geometry_.height;
  frame.stride = geometry_.width * bytes_per_pixel(geometry_.format);
  frame.format = geometry_.format;
  frame.seq = static_cast<std::uint64_t>(index);
  frame.device_ts_ns = epoch + index * period;
  frame.host_ts_ns = frame.device_ts_ns;
  frame.scene_index = index;
  return frame;
}

void CharucoSource::do_stop() {}

void CharucoSource::do_close() {
  pool_.reset();
}

}  // namespace mvpd::capture
