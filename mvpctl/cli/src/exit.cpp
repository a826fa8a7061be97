#include "mvpd/cli/exit.hpp"

#include <iostream>
#include <utility>

#include "mvpd/base/log.hpp"

namespace mvpd::cli {
namespace {

std::string& name_storage() {
  static std::string name = "mvpctl";
  return name;
}

}  // namespace

void set_program_name(std::string name) {
  name_storage() = std::move(name);
}

const std::string& program_name() {
  return name_storage();
}

void fail(int status, const std::string& message) {
  std::cerr << program_name() << ": " << message << "\n";
  exit_with(status);
}

void fail(const Error& error, const std::string& context) {
  fail(exit_status(error), context.empty() ? error.message : context + ": " + error.message);
}

void exit_with(int status) {
  // CLI11 hands a RuntimeError's code back from App::exit() without printing anything, which is
  // how a status leaves a subcommand callback through App::parse().
  throw CLI::RuntimeError(status);
}

int run_main(CLI::App& app, int argc, char** argv, const std::string& version) {
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", program_name() + " " + version);
  auto log_level = std::make_shared<std::string>("warn");
  app.add_option("--log-level", *log_level, "trace, debug, info, warn, error, critical, off")
      ->capture_default_str();
  app.parse_complete_callback([log_level] {
    if (auto status = setup_logging(*log_level); !status.ok()) {
      fail(kExitBadInput, "--log-level: " + status.error().message);
    }
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 reports usage errors with its own codes (106 and so on); ours is 2 for any bad input.
    return (e.get_exit_code() == 0 || dynamic_cast<const CLI::RuntimeError*>(&e)) ? code
                                                                                  : kExitBadInput;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace mvpd::cli
