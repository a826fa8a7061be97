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
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/capture/recording.hpp"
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
  static Result<std::unique_ptr<SyntheticSamples>> create(const config::RigConfig& rig, int persons,
                                                          std::uint64_t scene_seed,
                                                          std::int64_t stride,
                                                          int random_max_persons);

  Result<training::TrainSample> sample(std::int64_t index) override;
  // The people of sample `index` (what sample() renders), without rendering.
  std::vector<capture::PersonPose> poses(std::int64_t index) const;
  int views() const { return static_cast<int>(sources_.size()); }
  // Sample i shows scene frame first + i * stride (default 0): the stretch a daemon on the
  // real-time grid showed (its scene frame = real time / period modulo 2^20). Not for random
  // scenes, which draw a frame per sample.
  void set_first_frame(std::int64_t first) { first_frame_ = first; }

 private:
  SyntheticSamples() = default;
  std::shared_ptr<capture::SyntheticScene> scene_;
  std::vector<std::unique_ptr<capture::SyntheticSource>> sources_;
  std::vector<cv::Size> sizes_;
  std::int64_t stride_ = 1;
  std::int64_t first_frame_ = 0;
  std::uint64_t scene_seed_ = 0;
  int random_max_persons_ = 0;
};

// Sample i = frame set i (modulo the set count, so that training may run longer than the
// recording) of a recording made by `mvpctl record`, with the ground truth recorded with it
// (synthetic rigs record theirs per set). The views are the cameras of `rig` (the calibration),
// in the rig's order, each found by name in the recording; gray frames become BGR as in the
// daemon. Each sample is decoded from the files: a pure function of i.
class RecordingSamples final : public training::SampleSource {
 public:
  // Errors (kInvalidInput / kNotFound, naming the directory or file): the recording's own
  // errors, a rig camera the recording lacks, a recorded size other than the calibrated one, a
  // recording without frame sets or without ground truth.
  static Result<std::unique_ptr<RecordingSamples>> create(const std::string& dir,
                                                          const config::RigConfig& rig);

  // Errors: a frame that does not decode (kInvalidInput naming the camera file and frame).
  Result<training::TrainSample> sample(std::int64_t index) override;
  // Decodes set `index` (0 <= index < sets()) into BGR views, without the ground truth.
  Result<std::vector<cv::Mat>> images(std::int64_t index);
  // The ground truth recorded with set `index` (0 <= index < sets()).
  const std::vector<capture::PersonPose>& poses(std::int64_t index) const;
  std::int64_t sets() const { return static_cast<std::int64_t>(recording_.sets().size()); }
  int views() const { return static_cast<int>(cameras_.size()); }
  const capture::Recording& recording() const { return recording_; }

 private:
  RecordingSamples() = default;
  capture::Recording recording_;
  std::vector<int> cameras_;  // recording camera index of each view
};

}  // namespace mvpd::cli
