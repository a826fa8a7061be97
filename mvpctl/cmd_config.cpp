// mvpctl config check | show
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "dispatch.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/inference/model/checkpoint_index.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::cli {
namespace {

// The checkpoint a rig names is checked as far as possible without running the model: the rig
// loader already refused a missing, non-regular or oversized file; this reads the archive
// (CRC-32 of every member, libzip) and data.pkl's tensor names and shapes, and matches them
// against the model config, all without LibTorch (inference_model's checkpoint index): tens of
// milliseconds plus one read of the file. LibTorch's start-up alone costs about 2 s of CPU, which
// broke the 2 s bound. A build without libzip falls back to the LibTorch helper
// `mvpctl-model model verify` as a child process (about a second; a hung child is killed).
bool checkpoint_ok(const config::RigConfig& rig) {
  if (!rig.inference.enabled || rig.inference.checkpoint.empty()) return true;
  if (inference::can_verify_checkpoint_without_torch()) {
    auto model = inference::load_official_config(rig.inference.model_config);
    std::optional<Error> problem;
    if (!model.ok()) {
      problem = model.error();
    } else if (auto n =
                   inference::verify_checkpoint_without_torch(rig.inference.checkpoint, *model);
               !n.ok()) {
      problem = n.error();
    }
    if (!problem) return true;
    std::cerr << program_name() << ": " << problem->message << "\n"
              << program_name() << ": " << rig.source_file
              << ": inference.checkpoint is not usable\n";
    return false;
  }
  auto run = run_helper("mvpctl-model",
                        {"model", "verify", "--checkpoint", rig.inference.checkpoint,
                         "--model-config", rig.inference.model_config},
                        std::chrono::seconds(120));
  if (!run.ok()) {
    // No LibTorch helper installed (a build without LibTorch): say what was not checked.
    std::cerr << program_name() << ": " << rig.source_file
              << ": checkpoint not verified: " << run.error().message << "\n";
    return true;
  }
  if (run->timed_out) {
    std::cerr << program_name() << ": " << rig.source_file << ": checking the checkpoint "
              << rig.inference.checkpoint << " took more than 120 s; stopped\n";
    return false;
  }
  if (run->exit_status != 0) {
    std::cerr << run->output;
    if (!run->output.empty() && run->output.back() != '\n') std::cerr << "\n";
    std::cerr << program_name() << ": " << rig.source_file
              << ": inference.checkpoint is not usable\n";
    return false;
  }
  return true;
}

}  // namespace

void add_config_commands(CLI::App& app) {
  CLI::App* config = app.add_subcommand("config", describe("config"));
  config->require_subcommand(1);

  static std::vector<std::string> check_files;
  CLI::App* check = config->add_subcommand(
      "check",
      "Validate rig files and the checkpoints they name (CRC-32, names and shapes): exit 0 and a "
      "summary line each, or exit 2 with every problem");
  check->add_option("FILE", check_files, "rig YAML files")->required();
  check->callback([] {
    // Every file is checked (and each bad one reported) before the exit status is decided.
    bool all_ok = true;
    for (const std::string& file : check_files) {
      if (auto rig = load_rig_or_report(file)) {
        if (checkpoint_ok(*rig)) {
          std::cout << config::summary(*rig) << "\n";
        } else {
          all_ok = false;
        }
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
