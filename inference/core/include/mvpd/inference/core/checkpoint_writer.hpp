// Writer for the torch.save zip format: what the reader in checkpoint.hpp and PyTorch's own
// torch.load read (an OrderedDict of tensors in data.pkl, protocol 2, one storage record per
// distinct storage). Used for checkpoints mvpd makes itself (initialised or trained models), so
// the authors' Python code loads them with the official parameter names.
//
// Inference-internal header (includes ATen). Thread-safe; blocks on file I/O.
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/model/model_config.hpp"

namespace mvpd::inference {

// Writes `dict` (CPU or not; copied to CPU contiguous) to `path`, atomically (temp + rename).
// Tensors sharing a storage in `dict` share one record in the file, as torch.save does.
// Errors: kIo naming the file; kInvalidInput for a dtype torch.save cannot name.
Status write_tensor_file(const std::string& path, const TensorDict& dict);

// A state dict in the official layout for `config`, initialised as the authors' get_mvp leaves
// a fresh model (fixtures/init/ holds their statistics): PoseResNet convolutions N(0, 0.001) and
// BatchNorm 1/0; nn.Linear's own kaiming-uniform weights and uniform biases; xavier where their
// _reset_parameters says so (projective attention's value and output projections, the
// self-attention in-projection, reference_points); the sampling-offset grid, zero attention
// weights, a zero last pose layer and the focal prior bias; N(0, 1) embeddings; empty_weight
// [1, 1, 0.1]; decoder layers and per-layer heads as copies of the first. Float32, or float16
// when `half`. Deterministic for a seed on CPU.
Result<TensorDict> initialized_state_dict(const ModelConfig& config, std::uint64_t seed, bool half);

}  // namespace mvpd::inference
