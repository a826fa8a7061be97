// Making checkpoints without Python: an official-format state dict initialised from a seed, for
// demos, tests and as the start of training. LibTorch stays behind this header.
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/base/result.hpp"

namespace mvpd::inference {

// Reads the official model config at `model_config_path`, builds the official state-dict layout
// for it, initialises it from `seed` (fp16 when `half`) and writes it to `out_path` in the
// torch.save zip format (loadable by torch.load and by our reader). Blocking; thread-safe.
// Errors name the file: a bad model config, an unwritable output.
Status write_initialized_checkpoint(const std::string& model_config_path, std::uint64_t seed,
                                    bool half, const std::string& out_path);

// Rewrites the checkpoint `in_path` (validated against the model config) to `out_path` with its
// floating-point tensors in float16 (`half`) or float32, names and order unchanged: shipping a
// trained model at half the size. The network computes in float32 either way (the loader
// upcasts), so fp16 storage only rounds the weights. Blocking; thread-safe. Errors name the file.
Status convert_checkpoint(const std::string& model_config_path, const std::string& in_path,
                          bool half, const std::string& out_path);

// Checks that `checkpoint_path` is a regular file, a torch.save archive whose every zip member
// passes its CRC-32 check, and a state dict whose names and shapes match the model config at
// `model_config_path`; returns the number of tensors. Loads the whole file (about a second for
// the demo model including the process start of the caller). Blocking; thread-safe. Errors
// (kNotFound / kInvalidInput) name the file and the problem.
Result<std::size_t> verify_checkpoint(const std::string& model_config_path,
                                      const std::string& checkpoint_path);

}  // namespace mvpd::inference
