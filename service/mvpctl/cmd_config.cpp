// mvpctl config check | show
#include <iostream>

#include "commands.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::cli {
namespace {

// `config check` checks the rig against its model's view count: the model file is read by
// inference's (torch-free) reader, the one the daemon uses, not by config.
config::LoadOptions with_model_check() {
  config::LoadOptions o;
  o.model_views = [](const std::string& path) -> Result<int> {
    MVPD_ASSIGN_OR_RETURN(inference::ModelConfig model, inference::load_official_config(path));
    return model.num_views;
  };
  return o;
}

}  // namespace

void add_config_commands(CLI::App& app) {
  CLI::App* config = app.add_subcommand("config", "Validate and resolve rig YAML files");
  config->require_subcommand(1);

  static std::vector<std::string> check_files;
  CLI::App* check = config->add_subcommand(
      "check", "Validate rig files: exit 0 and a summary line each, or exit 2 with every problem");
  check->add_option("FILE", check_files, "rig YAML files")->required();
  check->callback([] {
    bool all_ok = true;
    for (const std::string& file : check_files) {
      Diagnostics diagnostics;
      auto rig = config::load_rig_config(file, diagnostics, with_model_check());
      if (rig.ok()) {
        std::cout << config::summary(rig.value()) << "\n";
      } else {
        all_ok = false;
        std::cerr << diagnostics.format();
        std::cerr << file << ": " << diagnostics.size() << " problem"
                  << (diagnostics.size() == 1 ? "" : "s") << "\n";
      }
    }
    if (!all_ok) throw CLI::RuntimeError(kExitBadInput);
  });

  static std::string show_file;
  CLI::App* show = config->add_subcommand("show", "Print the fully resolved configuration as YAML");
  show->add_option("FILE", show_file, "rig YAML file")->required();
  show->callback([] {
    Diagnostics diagnostics;
    auto rig = config::load_rig_config(show_file, diagnostics);
    if (!rig.ok()) {
      std::cerr << diagnostics.format();
      throw CLI::RuntimeError(kExitBadInput);
    }
    std::cout << config::to_yaml(rig.value());
  });
}

}  // namespace mvpd::cli
