// Shelf/Campus-style metrics, computed as Shelf.evaluate / Campus.evaluate of the official
// MvP/VoxelPose code does: PCP (percentage of correct parts) per actor, the average over the
// first three actors, PCP per bone group and actor, and Recall@500 mm. docs/evaluation.md states
// each rule with a worked example.
//
// Pure functions; any thread; no I/O.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/evaluation/frames.hpp"

namespace mvpd::evaluation {

inline constexpr std::size_t kPcpParts = 10;  // nine limbs + torso
// The official limbs (bone index 0..8); bone 9 is the torso, hip centre to Bottom-Head.
extern const std::array<std::array<int, 2>, 9> kPcpLimbs;

struct BoneGroup {
  const char* name;
  std::vector<int> bones;
};
// Head [8], Torso [9], Upper arms [5, 6], Lower arms [4, 7], Upper legs [1, 2], Lower legs [0, 3].
const std::vector<BoneGroup>& pcp_bone_groups();

struct PcpOptions {
  // Number of actors (len(actor_3d) in the official code). 0: one more than the largest actor
  // index in the input (GT entries without an actor index are numbered by position).
  std::size_t num_actors = 0;
  std::size_t average_actors = 3;  // avg_pcp = np.mean(actor_pcp[:3])
  double recall_threshold_mm = 500.0;
  double alpha = 0.5;
};

struct PcpMetrics {
  std::vector<double> actor_pcp;  // correct_parts / (total_parts + 1e-8); 0 for absent actors
  double avg_pcp = 0.0;           // mean of the first average_actors values (NaN if none)
  std::size_t average_actors = 0;
  // bone_person_pcp[group][actor], groups in pcp_bone_groups() order.
  std::vector<std::vector<double>> bone_person_pcp;
  double recall_500mm = 0.0;  // match_gt / (total_gt + 1e-8)
  double recall_threshold_mm = 500.0;
  std::size_t total_gt = 0;           // present (actor, frame) pairs
  std::size_t match_gt = 0;           // of those, nearest kept pred within recall_threshold_mm
  std::vector<double> correct_parts;  // per actor
  std::vector<double> total_parts;    // per actor
  std::vector<std::array<double, kPcpParts>> bone_correct;  // per actor, per bone
  std::size_t frames = 0;
  std::size_t kept_rows = 0;
  std::size_t dropped_rows = 0;
  // Frames with a present actor but no kept row. The official code raises ValueError there
  // (np.stack of an empty list); we count each present actor of such a frame as a miss
  // (10 incorrect parts, not matched) and report the number of such frames.
  std::size_t frames_without_predictions = 0;
};

// Fails when a present actor or a kept row does not have exactly 14 joints, or an actor index is
// out of range.
Result<PcpMetrics> evaluate_pcp(const std::vector<Frame>& frames, const PcpOptions& options = {});

}  // namespace mvpd::evaluation
