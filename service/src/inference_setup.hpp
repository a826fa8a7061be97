// The one place where the rig's inference section becomes an inference::Pipeline (used by the
// daemon and by --check). Internal to service/.
#pragma once

#include <algorithm>
#include <atomic>
#include <memory>
#include <thread>

#include "mvpd/config/rig.hpp"
#include "mvpd/inference/cameras.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/inference/pipeline.hpp"

namespace mvpd::service {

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
  return inference::Pipeline::create(model, rig.inference.checkpoint, std::move(cameras), options);
}

}  // namespace mvpd::service
