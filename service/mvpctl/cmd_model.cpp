// mvpctl model init: make an official-format checkpoint without Python.
#include <iostream>

#include "commands.hpp"
#include "mvpd/inference/model_init.hpp"

namespace mvpd::cli {

void add_model_commands(CLI::App& app) {
  CLI::App* model = app.add_subcommand("model", "Create MvP checkpoints");
  model->require_subcommand(1);
  struct Args {
    std::string model_config, output;
    std::uint64_t seed = 1;
    bool half = false;
  };
  static Args args;
  CLI::App* init = model->add_subcommand(
      "init", "Write a seeded, untrained state dict in the official layout (torch.save format)");
  init->add_option("--model-config", args.model_config, "official MvP config YAML")
      ->required()
      ->check(CLI::ExistingFile);
  init->add_option("--seed", args.seed, "initialisation seed")->capture_default_str();
  init->add_flag("--fp16", args.half, "store float16 weights (half the size)");
  init->add_option("-o,--output", args.output, "checkpoint to write")->required();
  init->callback([] {
    if (auto s = inference::write_initialized_checkpoint(args.model_config, args.seed, args.half,
                                                         args.output);
        !s.ok()) {
      fail(s.error().code == ErrorCode::kIo ? kExitFailure : kExitBadInput, s.error().message);
    }
    std::cerr << "wrote " << args.output << "\n";
  });
}

}  // namespace mvpd::cli
