// mvpctl config check | show
#include <iostream>

#include "commands.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/config/load.hpp"

namespace mvpd::cli {
void add_config_commands(CLI::App& app) {
  CLI::App* config = app.add_subcommand("config", describe("config"));
  config->require_subcommand(1);

  static std::vector<std::string> check_files;
  CLI::App* check = config->add_subcommand(
      "check", "Validate rig files: exit 0 and a summary line each, or exit 2 with every problem");
  check->add_option("FILE", check_files, "rig YAML files")->required();
  check->callback([] {
    // Every file is checked (and each bad one reported) before the exit status is decided.
    bool all_ok = true;
    for (const std::string& file : check_files) {
      if (auto rig = load_rig_or_report(file)) {
        std::cout << config::summary(*rig) << "\n";
      } else {
        all_ok = false;
      }
    }
    if (!all_ok) exit_with(kExitBadInput);
  });

  static std::string show_file;
  CLI::App* show = config->add_subcommand("show", "Print the fully resolved configuration as YAML");
  show->add_option("FILE", show_file, "rig YAML file")->required();
  show->callback([] { std::cout << config::to_yaml(load_rig_or_fail(show_file)); });
}

}  // namespace mvpd::cli
