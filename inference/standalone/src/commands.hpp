// The subcommands of mvpd-infer-check (see main.cpp for the usage text). Each returns the process
// exit status (0 ok, 1 a check failed or a runtime error, 2 bad input) after printing one line per
// error to stderr; each blocks for its whole run. Call from the main thread.
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::infer_check {

int cmd_parity(const std::vector<std::string>& args);
int cmd_bench(const std::vector<std::string>& args);
int cmd_prepare(const std::vector<std::string>& args);  // full build only (reads the YAML)
int cmd_info(const std::vector<std::string>& args);

// Prints "mvpd-infer-check: <message>" and returns exit_status(error).
int fail(const Error& error);

}  // namespace mvpd::infer_check
