#include "mvpd/capture/synthetic.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <random>

#include <spdlog/spdlog.h>

namespace mvpd::capture {

namespace {

constexpr double kPi = 3.14159265358979323846;

// std::mt19937_64's raw output is specified by the standard; distributions are not, so map the
// raw bits ourselves to stay identical across standard libraries.
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

struct Capsule {
  int a, b;       // joint indices; a == b: a sphere
  double radius;  // mm
  double shade;   // 0..1 darkening
  double lift;    // mm added to z of both ends (the head sphere sits above the neck)
};

// The body: limbs between Panoptic joints.
const Capsule kCapsules[] = {
    {0, 2, 150, 0.0, 0},                            // torso
    {3, 9, 60, 0.05, 0},                            // shoulders
    {6, 12, 80, 0.05, 0},                           // pelvis
    {0, 0, 105, -0.1, 150},                         // head
    {3, 4, 50, 0.15, 0},    {4, 5, 42, 0.15, 0},    // left arm
    {9, 10, 50, 0.3, 0},    {10, 11, 42, 0.3, 0},   // right arm
    {6, 7, 75, 0.2, 0},     {7, 8, 58, 0.2, 0},     // left leg
    {12, 13, 75, 0.35, 0},  {13, 14, 58, 0.35, 0},  // right leg
};

const cv::Scalar kPalette[] = {{40, 40, 200},  {200, 80, 30},  {40, 170, 40}, {20, 180, 220},
                               {180, 40, 180}, {200, 200, 40}, {90, 90, 90},  {30, 100, 160}};

}  // namespace

SyntheticScene::SyntheticScene(int persons, std::uint64_t seed, double fps)
    : seed_(seed), fps_(fps > 0 ? fps : 30.0), period_ns_(static_cast<std::int64_t>(1e9 / fps_)) {
  for (int p = 0; p < persons; ++p) {
    std::mt19937_64 rng(seed * 1000003ULL + static_cast<std::uint64_t>(p));
    Person s;
    // Circle centres stay near the middle so that the paths cross (occlusions).
    s.cx = uniform(rng, -600, 600);
    s.cy = uniform(rng, -600, 600);
    s.radius = uniform(rng, 500, 1400);
    s.speed = uniform(rng, 700, 1300);  // mm/s
    s.phase = uniform(rng, 0, 2 * kPi);
    s.direction = (rng() & 1) ? 1.0 : -1.0;
    s.scale = uniform(rng, 0.9, 1.1);
    people_.push_back(s);
  }
}

std::int64_t SyntheticScene::epoch_ns() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (epoch_ < 0) epoch_ = monotonic_ns() + period_ns_;
  return epoch_;
}

void SyntheticScene::poses(std::int64_t index, std::vector<PersonPose>& out) const {
  out.clear();
  const double t = static_cast<double>(index) / fps_;
  for (std::size_t p = 0; p < people_.size(); ++p) {
    const Person& s = people_[p];
    const double theta = s.phase + s.direction * s.speed / s.radius * t;
    const double bx = s.cx + s.radius * std::cos(theta);
    const double by = s.cy + s.radius * std::sin(theta);
    const double heading = theta + s.direction * kPi / 2;         // tangent to the circle
    const double fx = std::cos(heading), fy = std::sin(heading);  // forward
    const double lx = -fy, ly = fx;                               // left
    const double gait = 2 * kPi * s.speed * t / 1300.0;           // one stride per 1.3 m
    const double k = s.scale;
    auto at = [&](double f, double l, double z) -> calib::Vec3 {
      return {bx + f * fx + l * lx, by + f * fy + l * ly, z};
    };
    const double bob = 15 * std::fabs(std::cos(gait));
    PersonPose pose;
    pose.id = static_cast<int>(p);
    auto& j = pose.joints;
    j[0] = at(0, 0, 1500 * k + bob);
    j[1] = at(90 * k, 0, 1620 * k + bob);
    j[2] = at(0, 0, 950 * k + bob);
    auto arm = [&](double side, double swing, int sh, int el, int wr) {
      j[sh] = at(0, side * 190 * k, 1450 * k + bob);
      j[el] = {j[sh][0] + fx * std::sin(swing) * 290 * k, j[sh][1] + fy * std::sin(swing) * 290 * k,
               j[sh][2] - std::cos(swing) * 290 * k};
      const double fore = swing + 0.35;
      j[wr] = {j[el][0] + fx * std::sin(fore) * 260 * k, j[el][1] + fy * std::sin(fore) * 260 * k,
               j[el][2] - std::cos(fore) * 260 * k};
    };
    auto leg = [&](double side, double swing, int hip, int knee, int ankle) {
      j[hip] = at(0, side * 100 * k, 950 * k + bob);
      j[knee] = {j[hip][0] + fx * std::sin(swing) * 440 * k,
                 j[hip][1] + fy * std::sin(swing) * 440 * k, j[hip][2] - std::cos(swing) * 440 * k};
      const double bend =
          swing - 0.5 * std::max(0.0, std::sin(gait + (side > 0 ? 0 : kPi) + kPi / 2));
      j[ankle] = {j[knee][0] + fx * std::sin(bend) * 430 * k,
                  j[knee][1] + fy * std::sin(bend) * 430 * k,
                  j[knee][2] - std::cos(bend) * 430 * k};
    };
    const double swing = 0.45 * std::sin(gait);
    arm(+1, -0.8 * swing, 3, 4, 5);
    leg(+1, swing, 6, 7, 8);
    arm(-1, 0.8 * swing, 9, 10, 11);
    leg(-1, -swing, 12, 13, 14);
    out.push_back(pose);
  }
}

SyntheticSource::SyntheticSource(std::string name, int camera_index,
                                 const config::CameraConfig& camera,
                                 std::shared_ptr<SyntheticScene> scene)
    : Source(std::move(name), camera_index), camera_(camera), scene_(std::move(scene)) {}

SyntheticSource::~SyntheticSource() {
  close();
}

Status SyntheticSource::do_open() {
  const auto& cal = camera_.calibration;
  int w = camera_.source.width > 0 ? camera_.source.width : cal.width;
  int h = camera_.source.height > 0 ? camera_.source.height : cal.height;
  if (w <= 0 || h <= 0 || w > 16384 || h > 16384) {
    return error(ErrorCode::kInvalidInput, "synthetic camera needs a positive image size");
  }
  calib_ = cal;
  if (cal.width > 0 && cal.height > 0 && (cal.width != w || cal.height != h)) {
    // Rendering at another size than calibrated: scale the intrinsics with the image.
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
    // Colour formats (rgb24 is the rig default) are delivered as bgr8 like every colour frame.
    if (*f == PixelFormat::kGray8) {
      format = PixelFormat::kGray8;
    } else if (*f != PixelFormat::kBgr8 && *f != PixelFormat::kRgb8) {
      return error(ErrorCode::kInvalidInput,
                   "synthetic cameras render colour (rgb24, bgr8) or "
                   "mono8, not " +
                       camera_.source.pixel_format);
    }
  }
  geometry_ = {w, h, format, scene_->fps()};

  // Background: a grey gradient and the floor grid (z = 0, 500 mm squares), drawn once.
  cv::Mat bg(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    bg.row(y).setTo(cv::Scalar(150 + 60 * y / h, 140 + 60 * y / h, 130 + 60 * y / h));
  const double fxp = calib_.fx();
  for (int i = -8; i <= 8; ++i) {
    for (int axis = 0; axis < 2; ++axis) {
      const int segments = 32;
      for (int s = 0; s < segments; ++s) {
        double a0 = -4000 + 8000.0 * s / segments, a1 = -4000 + 8000.0 * (s + 1) / segments;
        double pts[6];
        if (axis == 0) {
          pts[0] = i * 500;
          pts[1] = a0;
          pts[2] = 0;
          pts[3] = i * 500;
          pts[4] = a1;
          pts[5] = 0;
        } else {
          pts[0] = a0;
          pts[1] = i * 500;
          pts[2] = 0;
          pts[3] = a1;
          pts[4] = i * 500;
          pts[5] = 0;
        }
        bool visible = true;
        for (int e = 0; e < 2; ++e) {
          const double* X = pts + 3 * e;
          const double z =
              calib_.R[2][0] * X[0] + calib_.R[2][1] * X[1] + calib_.R[2][2] * X[2] + calib_.t[2];
          visible = visible && z > 200;
        }
        if (!visible) continue;
        double uv[4];
        calib::project_points(calib_, pts, 2, uv);
        if (std::fabs(uv[0]) > 4 * w || std::fabs(uv[1]) > 4 * h || std::fabs(uv[2]) > 4 * w ||
            std::fabs(uv[3]) > 4 * h)
          continue;
        cv::line(bg,
                 cv::Point(static_cast<int>(std::lround(uv[0] * 16)),
                           static_cast<int>(std::lround(uv[1] * 16))),
                 cv::Point(static_cast<int>(std::lround(uv[2] * 16)),
                           static_cast<int>(std::lround(uv[3] * 16))),
                 cv::Scalar(95, 95, 95), std::max(1, static_cast<int>(fxp / 1000)), cv::LINE_8, 4);
      }
    }
  }
  background_.assign(bg.data, bg.data + bg.total() * bg.elemSize());
  pool_ = BufferPool::create(pool_size_, static_cast<std::size_t>(w) * h * bytes_per_pixel(format));
  return {};
}

void SyntheticSource::render(std::int64_t index, std::uint8_t* out) const {
  std::vector<PersonPose> poses;
  scene_->poses(index, poses);
  render_poses(poses, out);
}

void SyntheticSource::render_poses(const std::vector<PersonPose>& poses,
                                   std::uint8_t* out) const {
  const int w = geometry_.width, h = geometry_.height;
  const bool gray = geometry_.format == PixelFormat::kGray8;
  cv::Mat img;
  if (gray) {
    img.create(h, w, CV_8UC3);
  } else {
    img = cv::Mat(h, w, CV_8UC3, out);
  }
  std::memcpy(img.data, background_.data(), background_.size());

  struct Item {
    double depth;
    cv::Point a, b;
    int thickness;
    cv::Scalar color;
    bool sphere;
    int radius;
  };
  std::vector<Item> items;
  items.reserve(poses.size() * std::size(kCapsules));
  for (const auto& pose : poses) {
    const cv::Scalar base = kPalette[pose.id % static_cast<int>(std::size(kPalette))];
    for (const Capsule& c : kCapsules) {
      double X[6] = {pose.joints[c.a][0], pose.joints[c.a][1], pose.joints[c.a][2] + c.lift,
                     pose.joints[c.b][0], pose.joints[c.b][1], pose.joints[c.b][2] + c.lift};
      double z[2];
      for (int e = 0; e < 2; ++e) {
        z[e] = calib_.R[2][0] * X[3 * e] + calib_.R[2][1] * X[3 * e + 1] +
               calib_.R[2][2] * X[3 * e + 2] + calib_.t[2];
      }
      if (z[0] < 200 || z[1] < 200) continue;  // behind or too close to the camera
      double uv[4];
      calib::project_points(calib_, X, 2, uv);
      const double depth = 0.5 * (z[0] + z[1]);
      const double r_px = c.radius * calib_.fx() / depth;
      if (!(std::isfinite(uv[0]) && std::isfinite(uv[1]) && std::isfinite(uv[2]) &&
            std::isfinite(uv[3])) ||
          std::fabs(uv[0]) > 8 * w || std::fabs(uv[1]) > 8 * h) {
        continue;
      }
      Item it;
      it.depth = depth;
      it.a = cv::Point(static_cast<int>(std::lround(uv[0] * 16)),
                       static_cast<int>(std::lround(uv[1] * 16)));
      it.b = cv::Point(static_cast<int>(std::lround(uv[2] * 16)),
                       static_cast<int>(std::lround(uv[3] * 16)));
      it.sphere = c.a == c.b;
      it.radius = std::max(1, static_cast<int>(std::lround(r_px * 16)));
      it.thickness = std::max(1, static_cast<int>(std::lround(2 * r_px)));
      const double k = 1.0 - c.shade;
      it.color = cv::Scalar(std::min(255.0, base[0] * k + 20), std::min(255.0, base[1] * k + 20),
                            std::min(255.0, base[2] * k + 20));
      items.push_back(it);
    }
  }
  // Painter's algorithm: far capsules first, so nearer people occlude farther ones.
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& x, const Item& y) { return x.depth > y.depth; });
  for (const Item& it : items) {
    if (it.sphere) {
      cv::circle(img, it.a, it.radius, it.color, cv::FILLED, cv::LINE_8, 4);
    } else {
      cv::line(img, it.a, it.b, it.color, it.thickness, cv::LINE_8, 4);
    }
  }
  if (gray) {
    cv::Mat g(h, w, CV_8UC1, out);
    cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  }
}

Status SyntheticSource::do_start() {
  std::lock_guard<std::mutex> lock(mutex_);
  interrupted_ = false;
  const std::int64_t epoch = scene_->epoch_ns();
  const std::int64_t now = monotonic_ns();
  next_index_ = now <= epoch ? 0 : (now - epoch) / scene_->period_ns() + 1;
  return {};
}

void SyntheticSource::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  cv_.notify_all();
}

Result<Frame> SyntheticSource::do_next(int timeout_ms) {
  const std::int64_t epoch = scene_->epoch_ns();
  const std::int64_t period = scene_->period_ns();
  std::int64_t now = monotonic_ns();
  // A camera that fell behind (its consumer blocked it) skips to the current frame, as a real
  // sensor would: the sequence gap counts the lost frames.
  const std::int64_t current = now < epoch ? 0 : (now - epoch) / period;
  if (current > next_index_) {
    counters_.drops.fetch_add(static_cast<std::uint64_t>(current - next_index_),
                              std::memory_order_relaxed);
    next_index_ = current;
  }
  const std::int64_t due = epoch + next_index_ * period;
  if (due > now) {
    if (due - now > static_cast<std::int64_t>(timeout_ms) * 1000000) {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return interrupted_; });
      interrupted_ = false;
      return error(ErrorCode::kTimeout, "next frame not due yet");
    }
    std::unique_lock<std::mutex> lock(mutex_);
    if (cv_.wait_until(lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due)),
                       [&] { return interrupted_; })) {
      interrupted_ = false;
      return error(ErrorCode::kTimeout, "interrupted");
    }
  }
  Frame frame;
  frame.buffer = pool_->acquire();
  const std::int64_t index = next_index_++;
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
  // Stamped at the instant the frame was due on both clocks (the "exposure"), so that rendering
  // time on a busy machine does not smear the rig's synchronization.
  frame.host_ts_ns = frame.device_ts_ns;
  frame.scene_index = index;
  return frame;
}

void SyntheticSource::do_stop() {}

void SyntheticSource::do_close() {
  pool_.reset();
}

}  // namespace mvpd::capture
