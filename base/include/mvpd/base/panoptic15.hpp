// The 15 joints of the MvP / VoxelPose Panoptic models, in their order (also the order of
// capture/'s synthetic people): the names transport publishes, and each joint's left/right
// mirror, which training's peak statistics and evaluation's widths across the body read.
//
// Constants only; any thread.
#pragma once

#include <array>
#include <cstddef>

namespace mvpd {

inline constexpr std::size_t kPanoptic15Joints = 15;

inline constexpr std::array<const char*, kPanoptic15Joints> kPanoptic15JointNames{
    "neck",    "nose",       "mid_hip", "l_shoulder", "l_elbow", "l_wrist", "l_hip",  "l_knee",
    "l_ankle", "r_shoulder", "r_elbow", "r_wrist",    "r_hip",   "r_knee",  "r_ankle"};

// Each joint's left <-> right counterpart; -1 for neck, nose and mid-hip.
inline constexpr std::array<int, kPanoptic15Joints> kPanoptic15Mirror{-1, -1, -1, 9, 10, 11, 12, 13,
                                                                      14, 3,  4,  5, 6,  7,  8};

}  // namespace mvpd
