// Reader for files written by `torch.save` (zip serialization, PyTorch >= 1.6): official MvP
// checkpoints (`model_best.pth.tar`, a state dict, or a dict wrapping one under 'state_dict'),
// and the plain tensor dicts of the reference fixtures. LibTorch 1.13's torch::pickle_load cannot
// read OrderedDict state dicts, so this opens the zip with caffe2's PyTorchStreamReader and runs a
// small pickle interpreter for the opcodes torch.save emits.
//
// Inference-internal header (includes ATen). Functions are thread-safe and block on file I/O.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <utility>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"

namespace mvpd::inference {

// Name -> tensor, in file order. Tensors that shared one storage in the file still share it.
struct TensorDict {
  std::vector<std::pair<std::string, at::Tensor>> entries;

  const at::Tensor* find(const std::string& name) const;
  std::vector<std::string> names() const;
};

// Reads the dict of tensors in `path`. Accepts a top-level dict of tensors, or a dict with a
// 'state_dict' (or 'model') entry that is one; strips a 'module.' prefix shared by every key
// (checkpoints saved from nn.DataParallel). Tensors keep their stored dtype (fp32, fp16, ...).
// The path must be a regular file (base/input_file.hpp: a directory, FIFO or device is refused
// before anything opens it), and every zip member's CRC-32 is verified (libzip) before the
// archive is interpreted: a flipped byte anywhere is an error naming the member.
// Errors (kInvalidInput / kNotFound / kIo) name the file and the problem: missing file, not a
// regular file, legacy pre-zip format, corrupt archive or member (CRC-32), unsupported pickle
// content, missing storage record.
Result<TensorDict> read_tensor_file(const std::string& path);

// Checks `dict` against the official layout for `config`: every entry present with the right
// shape, nothing unexpected. The error lists the missing, unexpected and mis-shaped names.
Status validate_state_dict(const TensorDict& dict, const ModelConfig& config,
                           const std::string& path);

}  // namespace mvpd::inference
