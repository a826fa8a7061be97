// Sample sources with exact ground truth for mvpctl's training and evaluation commands. This is
// where capture (the synthetic scene, recordings) meets training, which stays ignorant of
// capture: each source implements mvpd::training::SampleSource.
//
// Thread context: a source is used from one thread at a time; sample() blocks while rendering
// or reading. Errors name the rig file or recording and the sample.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/capture/synthetic.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/training/trainer.hpp"

namespace mvpd::cli {

// Sample i, rendered into every camera of the rig:
//  - one scene (default): frame i * stride of the rig's synthetic scene;
//  - random scenes (--random-scenes P): a scene of its own per sample, 1..P people with a seed
//    and a frame drawn from (scene seed, i), so that a model sees many walkers, paths and
//    crossings instead of the few circles of one scene.
// Either way a pure function of (rig, options, i), so runs are reproducible and resumable.
class SyntheticSamples final : public training::SampleSource {
 public:
  // Errors: a camera whose render size differs from its calibration, a source that fails to
  // open. `random_max_persons` > 0 selects random scenes of 1..that many people.
  static Result<std::unique_ptr<SyntheticSamples>> create(const config::RigConfig& rig,
                                                          int persons, std::uint64_t scene_seed,
                                                          std::int64_t stride,
                                                          int random_max_persons);

  Result<training::TrainSample> sample(std::int64_t index) override;
  // The people of sample `index` (what sample() renders), without rendering.
  std::vector<capture::PersonPose> poses(std::int64_t index) const;
  int views() const { return static_cast<int>(sources_.size()); }

 private:
  SyntheticSamples() = default;
  std::shared_ptr<capture::SyntheticScene> scene_;
  std::vector<std::unique_ptr<capture::SyntheticSource>> sources_;
  std::vector<cv::Size> sizes_;
  std::int64_t stride_ = 1;
  std::uint64_t scene_seed_ = 0;
  int random_max_persons_ = 0;
};

}  // namespace mvpd::cli
