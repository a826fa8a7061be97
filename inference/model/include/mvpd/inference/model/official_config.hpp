// Reader for the official MvP experiment YAML (configs/panoptic/best_model_config.yaml and its
// siblings in the authors' repository), so users point mvpd at the config that came with their
// checkpoint. Keys unknown to the authors' lib/core/config.py are errors there and here; keys
// that do not change inference are accepted and ignored.
//
// LibTorch-free. Thread-safe; blocks on reading the file.
#pragma once

#include <string>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/options/options.hpp"  // kModelConfigInput

namespace mvpd::inference {

// Parses and validates `path`. Errors name the file, the key and its line ("cfg.yaml:12:
// DECODER.nhead must be an integer").
Result<ModelConfig> load_official_config(const std::string& path);
Result<ModelConfig> parse_official_config(const std::string& yaml_text, const std::string& name);

}  // namespace mvpd::inference
