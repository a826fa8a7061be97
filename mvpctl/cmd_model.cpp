// mvpctl model init | convert | verify: make, convert and check official-format checkpoints.
#include <iostream>

#include "commands.hpp"
#include "mvpd/inference/model_init.hpp"

namespace mvpd::cli {

void add_model_commands(CLI::App& app) {
  CLI::App* model = app.add_subcommand("model", describe("model"));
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
      fail(s.error());
    }
    std::cerr << "wrote " << args.output << "\n";
  });

  struct ConvertArgs {
    std::string model_config, input, output;
    bool half = false, full = false;
  };
  static ConvertArgs conv;
  CLI::App* convert = model->add_subcommand(
      "convert", "Rewrite a checkpoint with float16 (--fp16) or float32 (--fp32) weights");
  convert->add_option("CHECKPOINT", conv.input, "official-format checkpoint to read")
      ->required()
      ->check(CLI::ExistingFile);
  convert->add_option("--model-config", conv.model_config, "official MvP config YAML")
      ->required()
      ->check(CLI::ExistingFile);
  auto* fp16 = convert->add_flag("--fp16", conv.half, "store float16 weights (half the size)");
  auto* fp32 = convert->add_flag("--fp32", conv.full, "store float32 weights");
  fp16->excludes(fp32);
  convert->add_option("-o,--output", conv.output, "checkpoint to write")->required();
  convert->callback([] {
    if (!conv.half && !conv.full) fail(kExitBadInput, "model convert needs --fp16 or --fp32");
    if (auto s =
            inference::convert_checkpoint(conv.model_config, conv.input, conv.half, conv.output);
        !s.ok()) {
      fail(s.error());
    }
    std::cerr << "wrote " << conv.output << "\n";
  });

  // Run by the light `mvpctl config check` as a child process (it must not link LibTorch), and
  // usable by hand. Hidden from --help listings of `model` (group ""): an internal check.
  struct VerifyArgs {
    std::string model_config, checkpoint;
  };
  static VerifyArgs ver;
  CLI::App* verify = model->add_subcommand(
      "verify",
      "Check a checkpoint: regular file, zip members' CRC-32, names and shapes match the model "
      "config");
  verify->group("");
  verify->add_option("--checkpoint", ver.checkpoint, "checkpoint to check")->required();
  verify->add_option("--model-config", ver.model_config, "official MvP config YAML")->required();
  verify->callback([] {
    auto n = inference::verify_checkpoint(ver.model_config, ver.checkpoint);
    if (!n.ok()) fail(n.error());
    std::cout << "checkpoint " << ver.checkpoint << ": " << *n << " tensors, CRC-32 verified, "
              << "matches " << ver.model_config << "\n";
  });
}

}  // namespace mvpd::cli
