// Synthetic walking people for the tracker tests: Panoptic-15 skeletons (the joint order MvP
// predicts) walking in straight lines with swinging limbs (rigid bones, so bone lengths are
// known), and noisy "network" detections of them.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "mvpd/tracking/tracker.hpp"

namespace mvpd::tracking::testing {

constexpr int kJoints = 15;
constexpr double kPi = 3.14159265358979323846;

struct Walker {
  double x0 = 0, y0 = 0;     // mm at t = 0
  double vx = 1400, vy = 0;  // mm/s (1.4 m/s: walking)
  double phase = 0;          // gait phase, rad
  double scale = 1;          // body size
  double swing = 0.45;       // leg swing amplitude, rad
  double step_hz = 0.9;      // gait cycles per second
};

// Bone lengths of the skeleton below (mm at scale 1), in panoptic15_bones() order.
inline std::vector<double> walker_bone_lengths(double scale = 1) {
  std::vector<double> out;
  // neck-nose, neck-hip, neck-lsho, lsho-lelb, lelb-lwri, neck-rsho, rsho-relb, relb-rwri,
  // hip-lhip, hip-rhip, lhip-lknee, lknee-lank, rhip-rknee, rknee-rank
  const double l[] = {
      std::hypot(80.0, 100.0), 600, 180, 280, 260, 180, 280, 260, 100, 100, 430, 420, 430, 420};
  for (double v : l) out.push_back(v * scale);
  return out;
}

inline std::vector<Joint3> walker_pose(const Walker& w, double t) {
  const double speed = std::hypot(w.vx, w.vy);
  const double fx = speed > 0 ? w.vx / speed : 1, fy = speed > 0 ? w.vy / speed : 0;
  const double lx = -fy, ly = fx;  // to the walker's left
  const double cx = w.x0 + w.vx * t, cy = w.y0 + w.vy * t, s = w.scale;
  const double g = 2 * kPi * w.step_hz * t + w.phase;
  std::vector<Joint3> j(kJoints);
  auto at = [&](double fwd, double left, double up) {
    return Joint3{static_cast<float>(cx + fwd * fx + left * lx),
                  static_cast<float>(cy + fwd * fy + left * ly), static_cast<float>(up)};
  };
  // Torso.
  j[0] = at(0, 0, 1500 * s);         // neck
  j[1] = at(80 * s, 0, 1600 * s);    // nose
  j[2] = at(0, 0, 900 * s);          // mid hip
  j[3] = at(0, 180 * s, 1500 * s);   // l shoulder
  j[9] = at(0, -180 * s, 1500 * s);  // r shoulder
  j[6] = at(0, 100 * s, 900 * s);    // l hip
  j[12] = at(0, -100 * s, 900 * s);  // r hip
  // A limb hanging from a joint at height z0, swung by angle a, two segments.
  auto limb = [&](int mid, int end, double left, double z0, double l1, double l2, double a,
                  double bend) {
    const double f1 = l1 * s * std::sin(a), z1 = z0 - l1 * s * std::cos(a);
    const double f2 = f1 + l2 * s * std::sin(a + bend), z2 = z1 - l2 * s * std::cos(a + bend);
    j[mid] = at(f1, left, z1);
    j[end] = at(f2, left, z2);
  };
  const double leg = w.swing * std::sin(g);
  limb(7, 8, 100 * s, 900 * s, 430, 420, leg, -0.2 * (1 + std::sin(g)));
  limb(13, 14, -100 * s, 900 * s, 430, 420, -leg, -0.2 * (1 - std::sin(g)));
  // Arms swing against the legs.
  limb(4, 5, 180 * s, 1500 * s, 280, 260, -0.6 * leg, 0.3 + 0.2 * std::sin(g));
  limb(10, 11, -180 * s, 1500 * s, 280, 260, 0.6 * leg, 0.3 - 0.2 * std::sin(g));
  return j;
}

// A detection of `truth` with isotropic Gaussian noise (mm per axis) and the given confidences.
inline Detection noisy(const std::vector<Joint3>& truth, double sigma_mm, std::mt19937& rng,
                       float score = 0.9f, float conf = 0.9f) {
  std::normal_distribution<double> n(0, sigma_mm);
  Detection d;
  d.score = score;
  d.joints_mm = truth;
  for (auto& p : d.joints_mm) {
    p.x += static_cast<float>(n(rng));
    p.y += static_cast<float>(n(rng));
    p.z += static_cast<float>(n(rng));
  }
  d.joint_confidence.assign(truth.size(), conf);
  return d;
}

inline double dist(const Joint3& a, const Joint3& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                   (a.z - b.z) * (a.z - b.z));
}

inline double mean_joint_distance(const std::vector<Joint3>& a, const std::vector<Joint3>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += dist(a[i], b[i]);
  return s / static_cast<double>(a.size());
}

inline std::int64_t ns(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

// Frame-set stamps start at an arbitrary CLOCK_MONOTONIC value, like a real host's.
constexpr std::int64_t kT0 = 123'456'789'000LL;

}  // namespace mvpd::tracking::testing
