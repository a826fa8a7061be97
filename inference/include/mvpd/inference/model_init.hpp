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

}  // namespace mvpd::inference
