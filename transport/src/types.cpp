#include <time.h>

#include "mvpd/transport/synthetic.hpp"
#include "mvpd/transport/types.hpp"

#include "mvpd/base/panoptic15.hpp"

#include <cmath>

namespace mvpd::transport {

const char* to_string(TrackState state) {
  switch (state) {
    case TrackState::kUntracked:
      return "untracked";
    case TrackState::kTentative:
      return "tentative";
    case TrackState::kConfirmed:
      return "confirmed";
    case TrackState::kCoasting:
      return "coasting";
  }
  return "invalid";
}

Skeleton panoptic15_skeleton(const std::string& rig) {
  Skeleton s;
  s.rig = rig;
  s.skeleton_id = kSkeletonPanoptic15;
  s.name = "panoptic15";
  // Joint order of the MvP / VoxelPose Panoptic models.
  s.joint_names.assign(kPanoptic15JointNames.begin(), kPanoptic15JointNames.end());
  s.bones = {{0, 1},   {0, 2}, {0, 3},  {3, 4}, {4, 5}, {0, 9},   {9, 10},
             {10, 11}, {2, 6}, {2, 12}, {6, 7}, {7, 8}, {12, 13}, {13, 14}};
  return s;
}

Skeleton shelf14_skeleton(const std::string& rig) {
  Skeleton s;
  s.rig = rig;
  s.skeleton_id = kSkeletonShelf14;
  s.name = "shelf14";
  s.joint_names = {"r_ankle", "r_knee",  "r_hip",   "l_hip",      "l_knee",
                   "l_ankle", "r_wrist", "r_elbow", "r_shoulder", "l_shoulder",
                   "l_elbow", "l_wrist", "neck",    "head_top"};
  s.bones = {{0, 1},   {1, 2}, {3, 4}, {4, 5},  {6, 7},  {7, 8},  {9, 10},
             {10, 11}, {2, 3}, {8, 9}, {8, 12}, {9, 12}, {12, 13}};
  return s;
}

namespace {
// A standing person in Panoptic order, metres, z up, facing +y.
constexpr float kTemplate[15][3] = {
    {0.00f, 0.00f, 1.50f},   // neck
    {0.00f, 0.05f, 1.65f},   // nose
    {0.00f, 0.00f, 0.95f},   // mid hip
    {0.18f, 0.00f, 1.45f},   // l shoulder
    {0.25f, 0.00f, 1.18f},   // l elbow
    {0.28f, 0.02f, 0.92f},   // l wrist
    {0.10f, 0.00f, 0.93f},   // l hip
    {0.11f, 0.01f, 0.50f},   // l knee
    {0.11f, 0.00f, 0.08f},   // l ankle
    {-0.18f, 0.00f, 1.45f},  // r shoulder
    {-0.25f, 0.00f, 1.18f},  // r elbow
    {-0.28f, 0.02f, 0.92f},  // r wrist
    {-0.10f, 0.00f, 0.93f},  // r hip
    {-0.11f, 0.01f, 0.50f},  // r knee
    {-0.11f, 0.00f, 0.08f},  // r ankle
};
}  // namespace

PoseFrame make_synthetic_frame(const std::string& rig, std::uint64_t seq, int persons,
                               std::int64_t stamp_ns) {
  PoseFrame f;
  f.rig = rig;
  f.seq = seq;
  f.stamp_ns = stamp_ns;
  f.skeleton_id = kSkeletonPanoptic15;
  f.persons.resize(persons > 0 ? static_cast<std::size_t>(persons) : 0);
  // Phase from seq modulo a period so floats stay exact for any seq.
  const double phase = static_cast<double>(seq % 3000) * (2.0 * M_PI / 300.0);
  for (std::size_t i = 0; i < f.persons.size(); ++i) {
    Person& p = f.persons[i];
    // What a tracker publishes for people seen since the stream began: confirmed tracks.
    p.id = static_cast<std::uint32_t>(i + 1);
    p.state = TrackState::kConfirmed;
    p.age_s = static_cast<float>(static_cast<double>(seq % 3000) / 30.0);
    p.score = 0.5f + 0.5f * static_cast<float>((i * 37) % 100) / 100.0f;
    const double cx = static_cast<double>(i % 10) * 1.0 - 4.5;
    const double cy = static_cast<double>(i / 10) * 1.0 - 4.5;
    const double a = phase + static_cast<double>(i);
    const float ox = static_cast<float>(cx + 0.2 * std::cos(a));
    const float oy = static_cast<float>(cy + 0.2 * std::sin(a));
    p.joints.resize(15);
    for (std::size_t j = 0; j < 15; ++j) {
      p.joints[j] = Joint{kTemplate[j][0] + ox, kTemplate[j][1] + oy, kTemplate[j][2],
                          0.6f + 0.025f * static_cast<float>(j)};
    }
  }
  return f;
}

}  // namespace mvpd::transport
