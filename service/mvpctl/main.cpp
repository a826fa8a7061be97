// mvpctl: configuration, calibration, inference, recording and pose-stream tools for mvpd.
#include <spdlog/spdlog.h>

#include <iostream>

#include "commands.hpp"
#include "mvpd/base/log.hpp"
#include "mvpd/service/allocator.hpp"

namespace mvpd::cli {

void fail(int code, const std::string& message) {
  std::cerr << "mvpctl: " << message << "\n";
  throw CLI::RuntimeError(code);
}

}  // namespace mvpd::cli

int main(int argc, char** argv) {
  mvpd::service::tune_allocator_for_tensors();  // before any thread (LibTorch's pools) exists
  CLI::App app{"mvpctl — tools for the mvpd multi-camera 3D pose service"};
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", std::string("mvpctl ") + MVPD_VERSION);
  std::string log_level = "warn";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off")
      ->capture_default_str();
  app.parse_complete_callback([&] {
    if (auto status = mvpd::setup_logging(log_level); !status.ok()) {
      std::cerr << "mvpctl: --log-level: " << status.error().message << "\n";
      throw CLI::RuntimeError(mvpd::cli::kExitBadInput);
    }
  });

  mvpd::cli::add_config_commands(app);
  mvpd::cli::add_calib_commands(app);
  mvpd::cli::add_model_commands(app);
  mvpd::cli::add_inference_commands(app);
  mvpd::cli::add_bench_commands(app);
  mvpd::cli::add_capture_commands(app);
  mvpd::cli::add_transport_commands(app);
  mvpd::cli::add_eval_commands(app);
  mvpd::cli::add_train_commands(app);
  mvpd::cli::add_predict_commands(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 reports usage errors with 106-ish codes; mvpd tools use 2 for any bad input.
    int code = app.exit(e);
    return (e.get_exit_code() == 0 || dynamic_cast<const CLI::RuntimeError*>(&e)) ? code : 2;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return 2;
  }
  return 0;
}
