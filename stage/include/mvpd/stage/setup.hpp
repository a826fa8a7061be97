// The one place where a rig becomes the parts of the frame stage: its inference section an
// inference::Pipeline, its tracking section and cameras an appearance::Describer. Used by the
// daemon (and mvpd --check) and by `mvpctl predict`, so that both build and describe the same way.
#pragma once

#include <algorithm>
#include <atomic>
#include <memory>
#include <thread>
#include <utility>
#include <vector>

#include "mvpd/appearance/describer.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/inference/cameras.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/inference/pipeline.hpp"

namespace mvpd::stage {

// Loads the model config and checkpoint (validated against each other) onto the configured
// device, with the rig's cameras in view order. `cancel` (borrowed, may be null) lets a shutdown
// abandon a forward pass between stages. Blocking (reads the checkpoint).
inline Result<std::unique_ptr<inference::Pipeline>> make_inference_pipeline(
    const config::RigConfig& rig, const std::atomic<bool>* cancel) {
  MVPD_ASSIGN_OR_RETURN(inference::ModelConfig model,
                        inference::load_official_config(rig.inference.model_config));
  std::vector<inference::ViewCamera> cameras;
  for (const auto& c : rig.cameras) cameras.push_back(inference::to_view_camera(c.calibration));
  inference::PipelineOptions options;
  options.device = rig.inference.device;
  // 0 = every core (LibTorch alone would default to one thread here).
  options.threads = rig.inference.threads > 0
                        ? rig.inference.threads
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  options.half = rig.inference.precision == "fp16";
  options.bf16 = rig.inference.precision == "bf16";
  options.cancel = cancel;
  options.refine = rig.inference.refine;
  options.duplicates = rig.inference.duplicates;
  return inference::Pipeline::create(model, rig.inference.checkpoint, std::move(cameras), options);
}

// The tracker's bones and joint threshold in the rig's cameras (the views, in order, that the
// model sees). kInvalidInput when the tracking section has no bones. Pure; never blocks.
inline Result<appearance::Describer> make_describer(const config::RigConfig& rig) {
  const tracking::TrackerOptions& t = rig.tracking.options;
  appearance::DescriberOptions o;
  o.bones = t.bones;
  o.num_joints = t.num_joints;
  o.min_joint_confidence = t.joint_confidence_threshold;
  std::vector<calib::Camera> cameras;
  for (const auto& c : rig.cameras) cameras.push_back(c.calibration);
  return appearance::Describer::create(std::move(o), std::move(cameras));
}

}  // namespace mvpd::stage
