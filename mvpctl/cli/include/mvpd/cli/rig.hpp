// Loading the rig file a command was given, reporting every problem of it the same way in every
// program: each diagnostic on its own line ("rig.yaml:12:5: unknown key 'fsp' (did you mean
// 'fps'?)"), then one summary line "<program>: [<flag> ]<path>: N problem(s)[; <consequence>]".
//
// Thread context: the main thread (writes stderr). Blocking: reads the rig file and the files it
// names (calibration, model config).
#pragma once

#include <optional>
#include <string>

#include "mvpd/config/rig.hpp"

namespace mvpd::cli {

// The loaded rig, or nullopt after the report above. `flag` names the option the path came from
// ("--config"); `consequence` ends the summary line ("nothing was started").
std::optional<config::RigConfig> load_rig_or_report(const std::string& path,
                                                    const std::string& flag = "",
                                                    const std::string& consequence = "");

// As load_rig_or_report; a rig that does not load ends the subcommand with exit status 2
// (bad input) through exit_with(). Call only where fail() may be called.
config::RigConfig load_rig_or_fail(const std::string& path, const std::string& flag = "");

}  // namespace mvpd::cli
