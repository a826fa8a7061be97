// Ground truth for the frame sets of synthetic and replayed rigs, kept OFF the live capture path:
// capture only stamps each frame set with its scene index (FrameSet::scene_index); a consumer
// that needs the poses (mvpctl predict, record, the training sample sources) owns one of these
// and looks them up by that index.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/capture/frame.hpp"
#include "mvpd/capture/options/options.hpp"

namespace mvpd::capture {

class SyntheticScene;
class Recording;

class GroundTruthSource {
 public:
  virtual ~GroundTruthSource() = default;
  // Fills `out` with the persons at `scene_index` (mm, rig world frame). Returns false (and
  // leaves `out` empty) for an index it has no ground truth for, e.g. -1. Thread-safe; does not
  // block (everything is in memory); allocates only when `out` lacks capacity.
  virtual bool poses(std::int64_t scene_index, std::vector<PersonPose>& out) const = 0;
};

// The people of a synthetic scene: a pure function of (persons, seed, fps, index), so this agrees
// with the scene the rig's synthetic cameras render.
std::unique_ptr<GroundTruthSource> scene_ground_truth(std::shared_ptr<const SyntheticScene> scene);

// The ground truth a recording holds for each of its sets (synthetic rigs record it).
std::unique_ptr<GroundTruthSource> recorded_ground_truth(const Recording& recording);

// The ground truth of a rig's frame sets, or nullptr when it has none: all cameras synthetic and
// sharing one scene, or all replaying one recording that holds ground truth. Blocking: opens the
// recording's index. Errors: those of Recording::open for a replay rig.
Result<std::unique_ptr<GroundTruthSource>> make_ground_truth(const RigOptions& rig);

}  // namespace mvpd::capture
