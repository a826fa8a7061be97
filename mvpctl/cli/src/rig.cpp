#include "mvpd/cli/rig.hpp"

#include <iostream>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/cli/exit.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::cli {
namespace {

// Every program checks the rig against its model's view count, with the model file read by
// inference's torch-free reader (the one the daemon loads the model with), not by config.
config::LoadOptions with_model_check() {
  config::LoadOptions o;
  o.model_views = [](const std::string& path) -> Result<int> {
    MVPD_ASSIGN_OR_RETURN(inference::ModelConfig model, inference::load_official_config(path));
    return model.num_views;
  };
  return o;
}

}  // namespace

std::optional<config::RigConfig> load_rig_or_report(const std::string& path,
                                                    const std::string& flag,
                                                    const std::string& consequence) {
  Diagnostics diagnostics;
  auto rig = config::load_rig_config(path, diagnostics, with_model_check());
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
