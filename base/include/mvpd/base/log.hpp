// Logging convention: every module logs through spdlog's default logger, which the binaries set
// up once with setup_logging(). Under systemd (JOURNAL_STREAM set) the pattern drops the
// timestamp and prefixes the sd-daemon priority "<N>" so journald records the level.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "mvpd/base/result.hpp"

namespace mvpd {

// Accepts trace, debug, info, warn, error, critical, off.
Result<int> parse_log_level(std::string_view name);

// Installs the default logger (stderr). Call once from main() before any thread starts.
// Errors: an unknown level name.
Status setup_logging(std::string_view level_name);

// Changes the level of the installed logger at run time (SIGHUP reload). Thread-safe.
Status set_log_level(std::string_view level_name);

}  // namespace mvpd
