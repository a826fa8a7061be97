// What a rig asks of inference (its `inference:` section): which model to run, on which device,
// at which precision, and the score threshold of the persons it reports. Inference owns the type;
// config/ parses the rig YAML into it (docs/configuration.md), and the frame stage turns it into a
// Pipeline (stage/setup.hpp). Header-only (standard library and base's InputLimits), so that the
// bottom layer (config) can include it without linking inference. Plain data; thread safety as for
// any value type.
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/base/input_file.hpp"

namespace mvpd::inference {

// The bounds of the two files a rig names for inference, which the model readers
// (mvpd/inference/model/) and config's loader (before the daemon starts) both check.
// A model config (the official MvP config YAML: ~5 KiB).
inline constexpr InputLimits kModelConfigInput{"model config", std::uint64_t{16} << 20};
// A torch.save checkpoint (the official MvP ResNet-50 one: ~700 MiB).
inline constexpr InputLimits kCheckpointInput{"checkpoint", std::uint64_t{16} << 30};

struct RunOptions {
  bool enabled = false;            // false when the section is absent
  std::string model_config;        // official MvP config YAML (absolute path)
  std::string checkpoint;          // official state-dict file (absolute path)
  std::string device = "cpu";      // cpu | cuda | cuda:N
  std::string precision = "fp32";  // fp32 | fp16 (CUDA only) | bf16 (backbone; AVX512_BF16 or CUDA)
  double score_threshold = 0.1;
  int threads = 0;  // CPU intra-op threads; 0 = number of cores
  // Views the model was built for: filled in by LoadOptions::model_views when the caller gives
  // one (config does not read the model file); 0 = not read.
  int model_views = 0;
};

}  // namespace mvpd::inference
