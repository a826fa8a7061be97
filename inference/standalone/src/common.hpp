// Shared pieces of mvpd-infer-check's subcommands: loading a model description, weights and the
// official preprocessed inputs, running the network once, and writing result files. Torch types
// appear here because the tool is part of inference's LibTorch side (it links
// mvpd::inference_core). Functions block on file I/O and on the forward pass; call from one thread.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::infer_check {

// The official inputs dict (`inputs.pt` of a reference fixture: views [V, 3, H, W] float32 and
// the per-view meta; see ../shared/fixtures/mvp/r18-3view/README.md).
struct OfficialInputs {
  at::Tensor images;                        // [V, 3, H, W] float32, CPU
  std::vector<inference::ViewInput> views;  // cameras and crops exactly as stored
};
Result<OfficialInputs> load_official_inputs(const std::string& path);

// What one forward pass produced, on the CPU in float32, per decoder layer.
struct LayerOutputs {
  std::vector<at::Tensor> poses;     // [1, N * J, 3] normalised
  std::vector<at::Tensor> poses_mm;  // [1, N * J, 3] world mm
  std::vector<at::Tensor> logits;    // [1, N, 2]
  at::Tensor scores() const;         // [N] sigmoid of the last layer's person logit
  double forward_ms = 0;  // wall time of backbone + decoder (first call: includes warm-up)
};

// Builds the network on `device` (backbone in fp16 when `half`) and runs it once on `inputs`.
// Errors: kInvalidInput for weights that do not fit the config; others classified by
// inference::classify_torch_exception.
Result<LayerOutputs> run_network(const inference::ModelConfig& config,
                                 const inference::TensorDict& weights,
                                 const std::string& weights_path, const OfficialInputs& inputs,
                                 const at::Device& device, bool half);

// Stores `out` as a tensor file (entries poses_<l>, poses_mm_<l>, logits_<l>) and reads it back.
Status write_layer_outputs(const std::string& path, const LayerOutputs& out);
Result<LayerOutputs> read_layer_outputs(const std::string& path, int layers);

// Writes `text` to `path` atomically; kIo naming the file.
Status write_text(const std::string& path, const std::string& text);

// The torch version this tool was compiled against ("1.13.1", "2.11.0").
std::string torch_version();

}  // namespace mvpd::infer_check
