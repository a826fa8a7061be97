#include "mvpd/capture/synthetic.hpp"

#include <time.h>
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

// Where a capsule's colour comes from. Limbs have fixed colours per side and segment (the same
// on every person), so that a network can tell a left wrist from a right one and an elbow from a
// knee; the shirt and trousers are the person's own.
enum class Paint { kShirt, kTrousers, kSkin, kFixed, kPersonShade };

struct Capsule {
  int a, b;          // joint indices; a == b: a sphere
  double radius;     // mm at body scale 1 (scaled by the person's size and girth)
  Paint paint;       // colour source
  cv::Scalar fixed;  // BGR, for Paint::kFixed
  double lift;       // mm added to z of both ends (the head sphere sits above the neck)
  double forward;    // mm moved along the person's facing direction (the face marker)
  double shade = 0;  // Paint::kPersonShade: darkening (0..1) of the person's one colour
};

// The walkers' body (scene `people`): one colour per person, shaded per limb.
const Capsule kWalkerCapsules[] = {
    {0, 2, 150, Paint::kPersonShade, {}, 0, 0, 0.0},     // torso
    {3, 9, 60, Paint::kPersonShade, {}, 0, 0, 0.05},     // shoulders
    {6, 12, 80, Paint::kPersonShade, {}, 0, 0, 0.05},    // pelvis
    {0, 0, 105, Paint::kPersonShade, {}, 150, 0, -0.1},  // head
    {3, 4, 50, Paint::kPersonShade, {}, 0, 0, 0.15},     // left arm
    {4, 5, 42, Paint::kPersonShade, {}, 0, 0, 0.15},
    {9, 10, 50, Paint::kPersonShade, {}, 0, 0, 0.3},  // right arm
    {10, 11, 42, Paint::kPersonShade, {}, 0, 0, 0.3},
    {6, 7, 75, Paint::kPersonShade, {}, 0, 0, 0.2},  // left leg
    {7, 8, 58, Paint::kPersonShade, {}, 0, 0, 0.2},
    {12, 13, 75, Paint::kPersonShade, {}, 0, 0, 0.35},  // right leg
    {13, 14, 58, Paint::kPersonShade, {}, 0, 0, 0.35},
};
const cv::Scalar kWalkerPalette[] = {{40, 40, 200},  {200, 80, 30},  {40, 170, 40}, {20, 180, 220},
                                     {180, 40, 180}, {200, 200, 40}, {90, 90, 90},  {30, 100, 160}};

// PersonPose::look bit of the actors' appearance (scene `actors`); walkers have look 0.
constexpr std::uint32_t kActorLook = 1u << 16;

// The actors' body (scene `actors`): limbs between Panoptic joints, and joint markers. Upper limbs
// are saturated, lower limbs light, left warm, right cool; elbows and knees carry white caps,
// wrists skin-coloured hands, ankles dark shoes; the head has a dark face marker in front, so
// facing is visible.
const Capsule kCapsules[] = {
    {0, 2, 150, Paint::kShirt, {}, 0, 0},                // torso
    {3, 9, 60, Paint::kShirt, {}, 0, 0},                 // shoulders
    {6, 12, 80, Paint::kTrousers, {}, 0, 0},             // pelvis
    {0, 0, 105, Paint::kSkin, {}, 150, 0},               // head
    {1, 1, 38, Paint::kFixed, {40, 30, 110}, 0, 45},     // face marker, in front of the nose
    {3, 4, 50, Paint::kFixed, {40, 40, 215}, 0, 0},      // left upper arm: red
    {4, 5, 42, Paint::kFixed, {70, 170, 250}, 0, 0},     // left forearm: orange
    {9, 10, 50, Paint::kFixed, {210, 90, 30}, 0, 0},     // right upper arm: blue
    {10, 11, 42, Paint::kFixed, {235, 210, 80}, 0, 0},   // right forearm: light cyan
    {6, 7, 75, Paint::kFixed, {30, 70, 150}, 0, 0},      // left thigh: brown
    {7, 8, 58, Paint::kFixed, {90, 215, 240}, 0, 0},     // left shin: yellow
    {12, 13, 75, Paint::kFixed, {120, 50, 40}, 0, 0},    // right thigh: navy
    {13, 14, 58, Paint::kFixed, {150, 220, 120}, 0, 0},  // right shin: mint
    {4, 4, 52, Paint::kFixed, {235, 235, 235}, 0, 0},    // left elbow cap
    {10, 10, 52, Paint::kFixed, {235, 235, 235}, 0, 0},  // right elbow cap
    {7, 7, 76, Paint::kFixed, {235, 235, 235}, 0, 0},    // left knee cap
    {13, 13, 76, Paint::kFixed, {235, 235, 235}, 0, 0},  // right knee cap
    {5, 5, 55, Paint::kSkin, {}, 0, 0},                  // left hand
    {11, 11, 55, Paint::kSkin, {}, 0, 0},                // right hand
    {8, 8, 65, Paint::kFixed, {35, 35, 35}, 0, 0},       // left shoe
    {14, 14, 65, Paint::kFixed, {35, 35, 35}, 0, 0},     // right shoe
};

// Shirts (BGR), one per person id; trousers and skin from short lists of their own.
const cv::Scalar kShirts[] = {{60, 160, 60}, {170, 60, 170}, {60, 200, 200}, {200, 200, 200},
                              {90, 90, 90},  {40, 110, 40},  {160, 120, 60}, {120, 60, 140}};
const cv::Scalar kTrousers[] = {{70, 50, 40}, {50, 50, 50}, {110, 100, 90}, {40, 60, 90}};
const cv::Scalar kSkins[] = {{130, 170, 225}, {90, 130, 185}, {60, 90, 140}, {150, 190, 235}};

// What a person does on top of walking, one action per cycle of a few seconds (the weight rises
// from 0 and falls back to 0 within the cycle, so actions blend into plain walking).
enum Action : int { kWalk, kArmsUp, kWave, kReach, kArmsOut, kCrouch, kBend, kActionCount };

std::uint64_t mix64(std::uint64_t x) {
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

}  // namespace

SyntheticScene::SyntheticScene(int persons, std::uint64_t seed, double fps, PeopleStyle style,
                               bool shared_clock)
    : style_(style),
      seed_(seed),
      fps_(fps > 0 ? fps : 30.0),
      period_ns_(static_cast<std::int64_t>(1e9 / fps_)),
      shared_clock_(shared_clock) {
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
    const bool actor = style == PeopleStyle::kActors;
    // The walkers draw the same numbers (same people from the same seed), mapped to one size
    // range and standard proportions.
    const double size = uniform(rng, 0, 1);
    s.scale = actor ? 0.85 + 0.3 * size : 0.9 + 0.2 * size;
    s.arm_scale = actor ? uniform(rng, 0.92, 1.08) : (rng(), 1.0);
    s.leg_scale = actor ? uniform(rng, 0.92, 1.08) : (rng(), 1.0);
    s.width = actor ? uniform(rng, 0.9, 1.15) : (rng(), 1.0);
    s.girth = actor ? uniform(rng, 0.85, 1.2) : (rng(), 1.0);
    s.action_period = uniform(rng, 2.5, 5.0);  // s
    s.action_phase = uniform(rng, 0, 1);
    s.action_key = rng();
    // Shirts differ between the people of one scene (up to the palette's size).
    s.shirt = static_cast<int>((mix64(seed) + static_cast<std::uint64_t>(p)) % std::size(kShirts));
    s.trousers = static_cast<int>(rng() % std::size(kTrousers));
    s.skin = static_cast<int>(rng() % std::size(kSkins));
    people_.push_back(s);
  }
}

std::int64_t SyntheticScene::epoch_ns() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (epoch_set_) return epoch_;
  epoch_set_ = true;
  if (!shared_clock_) {
    epoch_ = monotonic_ns() + period_ns_;
    return epoch_;
  }
  // The real-time grid: index n = real / period began `frac` ago; the scene counts it modulo
  // kCycle (so indices stay small), and index 0 lies k periods before it. Two processes agree
  // unless a cycle boundary (hours apart) falls between their starts.
  constexpr std::int64_t kCycle = std::int64_t{1} << 20;
  timespec rt{};
  ::clock_gettime(CLOCK_REALTIME, &rt);
  const std::int64_t mono = monotonic_ns();
  const std::int64_t real = static_cast<std::int64_t>(rt.tv_sec) * 1'000'000'000 + rt.tv_nsec;
  const std::int64_t n = real / period_ns_;
  const std::int64_t frac = real - n * period_ns_;
  const std::int64_t k = n % kCycle;
  epoch_ = mono - frac - k * period_ns_;
  return epoch_;
}

void SyntheticScene::poses(std::int64_t index, std::vector<PersonPose>& out) const {
  out.clear();
  const double t = static_cast<double>(index) / fps_;
  for (std::size_t p = 0; p < people_.size(); ++p) {
    const Person& s = people_[p];
    // The action of this cycle and its weight w (0 at the cycle's ends, 1 in its middle).
    const double cycle_pos = t / s.action_period + s.action_phase;
    const double cycle = std::floor(cycle_pos);
    const double frac = cycle_pos - cycle;
    const std::uint64_t draw =
        mix64(s.action_key + static_cast<std::uint64_t>(static_cast<std::int64_t>(cycle)));
    const int action =
        style_ == PeopleStyle::kActors ? static_cast<int>(draw % kActionCount) : kWalk;
    const double w = std::pow(std::sin(kPi * frac), 2);
    const double side_pick = (draw >> 8) & 1 ? 1.0 : -1.0;  // the waving arm
    const double amount = 0.6 + 0.4 * static_cast<double>((draw >> 16) & 0xFF) / 255.0;
    const double aw = action == kWalk ? 0 : w * amount;

    // Crouching people slow down; the walk never stops (the path keeps people apart in time).
    const double slow = action == kCrouch ? 1 - 0.5 * aw : 1.0;
    const double theta = s.phase + s.direction * s.speed / s.radius * t;
    const double bx = s.cx + s.radius * std::cos(theta);
    const double by = s.cy + s.radius * std::sin(theta);
    const double heading = theta + s.direction * kPi / 2;         // tangent to the circle
    const double fx = std::cos(heading), fy = std::sin(heading);  // forward
    const double lx = -fy, ly = fx;                               // left
    const double gait = 2 * kPi * s.speed * t / 1300.0;           // one stride per 1.3 m
    const double k = s.scale;
    const double ka = k * s.arm_scale, kl = k * s.leg_scale;
    // A point given in the person's frame (forward, left, up) relative to the ground under the
    // mid-hip, to the world.
    auto world = [&](double f, double l, double z) -> calib::Vec3 {
      return {bx + f * fx + l * lx, by + f * fy + l * ly, z};
    };

    const double thigh = 440 * kl, shin = 430 * kl;
    const double crouch = action == kCrouch ? aw : 0;
    const double bend = action == kBend ? aw : 0;
    // Squat: the hips drop by up to 40 % of the leg; thigh and shin fold symmetrically so that
    // the ankles stay under the hips, on the floor.
    const double drop = crouch * 0.4 * (thigh + shin);
    const double fold = std::acos(std::clamp((thigh + shin - drop) / (thigh + shin), -1.0, 1.0));
    const double bob = 15 * std::fabs(std::cos(gait)) * slow;
    const double hip_z = 950 * kl + bob - drop;
    // Upper-body lean (rad, forward): a little when crouching, up to 55 degrees when bending.
    const double lean = 0.25 * crouch + 0.95 * bend;
    const double cl = std::cos(lean), sl = std::sin(lean);
    // A point of the upper body (person frame, height above the mid-hip), leaned forward about
    // the hip.
    auto upper = [&](double f, double l, double up) -> std::array<double, 3> {
      return {f * cl + up * sl, l, -f * sl + up * cl};
    };
    auto to_world = [&](const std::array<double, 3>& q) { return world(q[0], q[1], hip_z + q[2]); };

    PersonPose pose;
    pose.id = static_cast<int>(p);
    pose.look =
        style_ == PeopleStyle::kActors
            ? kActorLook | static_cast<std::uint32_t>(s.shirt | (s.trousers << 4) | (s.skin << 8))
            : 0;
    pose.girth = s.girth * k;
    auto& j = pose.joints;
    const double torso = 550 * k;  // mid-hip to neck
    j[2] = world(0, 0, hip_z);
    j[0] = to_world(upper(0, 0, torso));
    j[1] = to_world(upper(90 * k, 0, torso + 120 * k));

    // Arms: a segment's direction in the person frame from an elevation angle (0 hangs down,
    // pi points up) in a vertical plane turned by an azimuth (0 forward, pi/2 sideways out).
    auto dir = [&](double elevation, double azimuth, double side) -> std::array<double, 3> {
      return {std::sin(elevation) * std::cos(azimuth),
              side * std::sin(elevation) * std::sin(azimuth), -std::cos(elevation)};
    };
    const double swing = 0.45 * std::sin(gait) * slow;
    auto arm = [&](double side, double walk_swing, int sh, int el, int wr) {
      // The walking swing, blended towards the action's pose.
      double e_up = walk_swing, az_up = 0, e_fore = walk_swing + 0.35, az_fore = 0;
      auto towards = [&](double e1, double a1, double e2, double a2, double weight) {
        e_up += (e1 - e_up) * weight;
        az_up += (a1 - az_up) * weight;
        e_fore += (e2 - e_fore) * weight;
        az_fore += (a2 - az_fore) * weight;
      };
      switch (action) {
        case kArmsUp:
          towards(2.8, 0.15, 2.95, 0.1, aw);
          break;
        case kWave:
          if (side == side_pick) {
            towards(2.1, 1.3, 2.6 + 0.45 * std::sin(2 * kPi * 2.5 * t), 0.9, aw);
          }
          break;
        case kReach:
          towards(1.55, 0.15, 1.6, 0.05, aw);
          break;
        case kArmsOut:
          towards(1.5, 1.5, 1.6, 1.5, aw);
          break;
        case kBend:
          towards(0.2, 0.1, 0.3, 0.1, aw);
          break;  // arms hang towards the floor
        default:
          break;
      }
      const std::array<double, 3> shoulder = {0, side * 190 * k * s.width, torso - 50 * k};
      const auto u = dir(e_up, az_up, side), v = dir(e_fore, az_fore, side);
      // Arm directions are relative to the torso: they lean with it.
      const std::array<double, 3> elbow = {shoulder[0] + u[0] * 290 * ka,
                                           shoulder[1] + u[1] * 290 * ka,
                                           shoulder[2] + u[2] * 290 * ka};
      const std::array<double, 3> wrist = {elbow[0] + v[0] * 260 * ka, elbow[1] + v[1] * 260 * ka,
                                           elbow[2] + v[2] * 260 * ka};
      j[sh] = to_world(upper(shoulder[0], shoulder[1], shoulder[2]));
      j[el] = to_world(upper(elbow[0], elbow[1], elbow[2]));
      j[wr] = to_world(upper(wrist[0], wrist[1], wrist[2]));
    };
    auto leg = [&](double side, double leg_swing, int hip, int knee, int ankle) {
      const double l = side * 100 * k * s.width;
      j[hip] = world(0, l, hip_z);
      const double a = leg_swing + fold;  // thigh: forward of vertical
      const double knee_flex =
          0.5 * std::max(0.0, std::sin(gait + (side > 0 ? 0 : kPi) + kPi / 2)) * slow;
      const double b = leg_swing - knee_flex - fold;  // shin
      const double kf = thigh * std::sin(a), kz = hip_z - thigh * std::cos(a);
      j[knee] = world(kf, l, kz);
      j[ankle] = world(kf + shin * std::sin(b), l, kz - shin * std::cos(b));
    };
    arm(+1, -0.8 * swing, 3, 4, 5);
    leg(+1, swing, 6, 7, 8);
    arm(-1, 0.8 * swing, 9, 10, 11);
    leg(-1, -swing, 12, 13, 14);
    out.push_back(pose);
  }
}

SyntheticSource::SyntheticSource(std::string name, int camera_index, const CameraOptions& camera,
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

void SyntheticSource::render_poses(const std::vector<PersonPose>& poses, std::uint8_t* out) const {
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
    const cv::Scalar shirt = kShirts[(pose.look & 0xF) % std::size(kShirts)];
    const cv::Scalar trousers = kTrousers[((pose.look >> 4) & 0xF) % std::size(kTrousers)];
    const cv::Scalar skin = kSkins[((pose.look >> 8) & 0xF) % std::size(kSkins)];
    // Facing direction (horizontal) from the nose relative to the neck, for the face marker.
    double face[2] = {pose.joints[1][0] - pose.joints[0][0], pose.joints[1][1] - pose.joints[0][1]};
    const double face_norm = std::hypot(face[0], face[1]);
    if (face_norm > 1e-6) {
      face[0] /= face_norm;
      face[1] /= face_norm;
    }
    const bool actor = (pose.look & kActorLook) != 0;
    const cv::Scalar person = kWalkerPalette[pose.id % static_cast<int>(std::size(kWalkerPalette))];
    const Capsule* capsules = actor ? kCapsules : kWalkerCapsules;
    const std::size_t count = actor ? std::size(kCapsules) : std::size(kWalkerCapsules);
    for (const Capsule* cp = capsules; cp != capsules + count; ++cp) {
      const Capsule& c = *cp;
      const double ox = c.forward * face[0], oy = c.forward * face[1];
      double X[6] = {pose.joints[c.a][0] + ox,     pose.joints[c.a][1] + oy,
                     pose.joints[c.a][2] + c.lift, pose.joints[c.b][0] + ox,
                     pose.joints[c.b][1] + oy,     pose.joints[c.b][2] + c.lift};
      double z[2];
      for (int e = 0; e < 2; ++e) {
        z[e] = calib_.R[2][0] * X[3 * e] + calib_.R[2][1] * X[3 * e + 1] +
               calib_.R[2][2] * X[3 * e + 2] + calib_.t[2];
      }
      if (z[0] < 200 || z[1] < 200) continue;  // behind or too close to the camera
      double uv[4];
      calib::project_points(calib_, X, 2, uv);
      const double depth = 0.5 * (z[0] + z[1]);
      const double r_px = c.radius * pose.girth * calib_.fx() / depth;
      if (!(std::isfinite(uv[0]) && std::isfinite(uv[1]) && std::isfinite(uv[2]) &&
            std::isfinite(uv[3])) ||
          std::fabs(uv[0]) > 8 * w || std::fabs(uv[1]) > 8 * h) {
        continue;
      }
      Item it;
      // Joint markers are drawn over the limbs they join (their centre is the limbs' end): the
      // bias brings them in front by their radius, not in front of nearer body parts.
      it.depth = c.a == c.b && c.lift == 0 ? depth - c.radius * pose.girth : depth;
      it.a = cv::Point(static_cast<int>(std::lround(uv[0] * 16)),
                       static_cast<int>(std::lround(uv[1] * 16)));
      it.b = cv::Point(static_cast<int>(std::lround(uv[2] * 16)),
                       static_cast<int>(std::lround(uv[3] * 16)));
      it.sphere = c.a == c.b;
      it.radius = std::max(1, static_cast<int>(std::lround(r_px * 16)));
      it.thickness = std::max(1, static_cast<int>(std::lround(2 * r_px)));
      switch (c.paint) {
        case Paint::kShirt:
          it.color = shirt;
          break;
        case Paint::kTrousers:
          it.color = trousers;
          break;
        case Paint::kSkin:
          it.color = skin;
          break;
        case Paint::kFixed:
          it.color = c.fixed;
          break;
        case Paint::kPersonShade: {
          const double k = 1.0 - c.shade;
          it.color =
              cv::Scalar(std::min(255.0, person[0] * k + 20), std::min(255.0, person[1] * k + 20),
                         std::min(255.0, person[2] * k + 20));
          break;
        }
      }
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
  pacer_.start(scene_->epoch_ns(), scene_->period_ns());
  return {};
}

void SyntheticSource::interrupt() {
  pacer_.interrupt();
}

Result<Frame> SyntheticSource::do_next(int timeout_ms) {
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
  // Stamped at the instant the frame was due on both clocks (the "exposure"), so that rendering
  // time on a busy machine does not smear the rig's synchronization.
  frame.host_ts_ns = frame.device_ts_ns;
  frame.scene_index = index;
  frame.trigger_index = index;  // the scene's frame index: the same instant on every camera
  return frame;
}

void SyntheticSource::do_stop() {}

void SyntheticSource::do_close() {
  pool_.reset();
}

}  // namespace mvpd::capture
