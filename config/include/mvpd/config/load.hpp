// Loading and validating rig YAML files.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::config {

struct LoadOptions {
  // Reads the number of views the official MvP model config at `path` (absolute, existing) was
  // built for. Config does not read model files itself (inference owns that format: the
  // torch-free reader is mvpd/inference/model/official_config.hpp); a caller that gives this
  // gets the cross-check "the rig has N cameras but the model ... takes M views" (at the
  // cameras list) and InferenceConfig::model_views filled in. An error from it is reported at
  // inference.model_config as "inference.model_config: <its message>". Called once per load, in
  // the loading thread. Unset: no model check, model_views stays 0.
  std::function<Result<int>(const std::string& path)> model_views;
};

// Reads, validates and resolves one rig file. Every problem found is added to `diagnostics`
// (file:line:column: sentence); the result is an error if there was at least one. Never throws,
// never crashes on malformed input (truncated YAML, wrong types, huge numbers, non-UTF-8 bytes).
// Blocking: reads the file and the files it references. Thread-safe.
Result<RigConfig> load_rig_config(const std::string& path, Diagnostics& diagnostics,
                                  const LoadOptions& options = {});

// The fully resolved configuration as YAML (defaults filled in), loadable again.
std::string to_yaml(const RigConfig& rig);

// One-line summary for `mvpctl config check`.
std::string summary(const RigConfig& rig);

}  // namespace mvpd::config
