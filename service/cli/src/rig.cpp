#include "mvpd/cli/rig.hpp"

#include <iostream>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/cli/exit.hpp"
#include "mvpd/config/load.hpp"

namespace mvpd::cli {

std::optional<config::RigConfig> load_rig_or_report(const std::string& path,
                                                    const std::string& flag,
                                                    const std::string& consequence) {
  Diagnostics diagnostics;
  auto rig = config::load_rig_config(path, diagnostics);
  if (rig.ok()) return std::move(rig).value();
  // The loader records every problem it returns an error for; the fallback covers an error
  // that came without one, so that the user never sees a bare "1 problem".
  if (diagnostics.empty()) diagnostics.add(path, 0, 0, rig.error().message);
  std::cerr << diagnostics.format();
  std::cerr << program_name() << ": " << (flag.empty() ? "" : flag + " ") << path << ": "
            << diagnostics.size() << (diagnostics.size() == 1 ? " problem" : " problems")
            << (consequence.empty() ? "" : "; " + consequence) << "\n";
  return std::nullopt;
}

config::RigConfig load_rig_or_fail(const std::string& path, const std::string& flag) {
  auto rig = load_rig_or_report(path, flag);
  if (!rig) exit_with(kExitBadInput);
  return std::move(*rig);
}

}  // namespace mvpd::cli
