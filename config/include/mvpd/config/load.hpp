// Loading and validating rig YAML files.
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::config {

// Reads, validates and resolves one rig file. Every problem found is added to `diagnostics`
// (file:line:column: sentence); the result is an error if there was at least one. Never throws,
// never crashes on malformed input (truncated YAML, wrong types, huge numbers, non-UTF-8 bytes).
// Blocking: reads the file and the files it references. Thread-safe.
Result<RigConfig> load_rig_config(const std::string& path, Diagnostics& diagnostics);

// The fully resolved configuration as YAML (defaults filled in), loadable again.
std::string to_yaml(const RigConfig& rig);

// One-line summary for `mvpctl config check`.
std::string summary(const RigConfig& rig);

}  // namespace mvpd::config
