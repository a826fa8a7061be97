// A plain-text form of ModelConfig for machines that have no YAML library: the inference-only
// build (cmake -DMVPD_INFERENCE_ONLY=ON, e.g. a GPU machine with nothing but a PyTorch LibTorch)
// reads the model description that the full build wrote from the authors' YAML
// (`mvpd-infer-check prepare`). The format is line-based, one field per line:
//
//   mvpd-model 1                 (first non-comment line: format and version)
//   num_views 5                  (key, then its value or space-separated values)
//   space_size 8000 8000 2000
//   # comment lines and blank lines are ignored
//
// Every ModelConfig field is a key named like the C++ member; all are required except
// convert_joint_format_indices (absent = no conversion), so a file from an older writer that
// lacks a field is rejected instead of silently taking a default. Doubles are written with 17
// significant digits and read back exactly.
//
// LibTorch-free, dependency-free. Thread-safe (no shared state); load_model_text blocks on reading
// the file.
#pragma once

#include <string>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"

namespace mvpd::inference {

// The text above for `config` (which should be valid); `source` goes into a comment line.
std::string format_model_text(const ModelConfig& config, const std::string& source = "");

// Parses and validates. Errors (kInvalidInput) name `name`, the line and the key:
// "model.txt:7: num_views must be an integer, not 'five'".
Result<ModelConfig> parse_model_text(const std::string& text, const std::string& name);

// Reads `path` (at most 64 KiB; kNotFound / kIo / kInvalidInput) and parses it.
Result<ModelConfig> load_model_text(const std::string& path);

}  // namespace mvpd::inference
