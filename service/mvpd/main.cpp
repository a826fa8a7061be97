// mvpd: the multi-camera 3D pose daemon. See docs/service.md.
//
//   mvpd --config rig.yaml [--log-level L] [--check]
//
// Exit codes (base's one table, mvpd/base/exit_code.hpp): 0 clean stop, 2 bad configuration
// (nothing started), 1 runtime failure.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "mvpd/base/exit_code.hpp"
#include "mvpd/base/log.hpp"
#include "mvpd/cli/exit.hpp"
#include "mvpd/cli/openmp.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/cli/stop.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/service/allocator.hpp"
#include "mvpd/service/check.hpp"
#include "mvpd/service/daemon.hpp"
#include "mvpd/service/notify.hpp"

namespace {

using mvpd::kExitBadInput;
using mvpd::kExitFailure;
using mvpd::kExitOk;

}  // namespace

int main(int argc, char** argv) {
  mvpd::cli::reexec_with_omp_wait_policy(argv);  // first: libgomp reads it when loaded
  mvpd::service::tune_allocator_for_tensors();   // before any thread exists
  mvpd::cli::set_program_name("mvpd");
  CLI::App app{"mvpd — real-time multi-camera 3D human pose service"};
  std::string config_path;
  std::string log_level;
  bool check_only = false;
  long stall_after = -1;
  app.add_option("-c,--config", config_path, "rig YAML file")->required();
  app.add_option("--log-level", log_level,
                 "trace, debug, info, warn, error, critical, off (default: service.log_level)");
  app.add_flag("--check", check_only,
               "validate config, calibration, checkpoint and cameras, then exit without streaming");
  app.add_option("--debug-stall-after", stall_after,
                 "testing: the inference worker hangs after N frame sets")
      ->group("");
  app.set_version_flag("--version", std::string("mvpd ") + MVPD_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return e.get_exit_code() == 0 ? code : kExitBadInput;
  }

  // Before any thread exists, so every thread inherits the blocked signal mask. A write to a
  // closed socket or pipe must come back as EPIPE, not end the daemon.
  auto signals = mvpd::cli::SignalSet::open({SIGTERM, SIGINT, SIGHUP});
  if (!signals.ok()) {
    std::cerr << "mvpd: " << signals.error().message << "\n";
    return mvpd::exit_status(signals.error());
  }
  std::signal(SIGPIPE, SIG_IGN);
  if (auto s = mvpd::setup_logging(log_level.empty() ? "info" : log_level); !s.ok()) {
    std::cerr << "mvpd: --log-level: " << s.error().message << "\n";
    return kExitBadInput;
  }

  auto rig = mvpd::cli::load_rig_or_report(config_path, "", "nothing was started");
  if (!rig) return kExitBadInput;
  if (log_level.empty()) (void)mvpd::set_log_level(rig->service.log_level);

  if (check_only) {
    auto report = mvpd::service::check_rig(rig.value());
    for (const auto& line : report.lines) std::cout << line << "\n";
    if (!report.ok) {
      std::cerr << "mvpd: " << config_path << ": check failed\n";
      return kExitBadInput;
    }
    std::cout << config_path << ": check passed\n";
    return kExitOk;
  }

  mvpd::service::SystemdNotifier notifier;
  notifier.status("starting");
  mvpd::service::DaemonOptions options;
  options.stall_after_sets = stall_after;
  auto daemon = mvpd::service::Daemon::create(rig.value(), options);
  if (!daemon.ok()) {
    spdlog::critical("{}", daemon.error().message);
    return mvpd::exit_status(daemon.error());
  }
  if (auto s = (*daemon)->start(); !s.ok()) {
    spdlog::critical("cannot start: {}", s.error().message);
    return mvpd::exit_status(s.error());
  }
  spdlog::info("mvpd started: rig '{}', {} cameras", rig->name, rig->cameras.size());

  int exit_code = kExitOk;
  bool stopping = false;
  std::thread stopper;
  std::atomic<bool> stopped{false};
  while (!stopped.load()) {
    const auto signal = signals->wait(std::chrono::milliseconds(250));
    if (signal == SIGTERM || signal == SIGINT) {
      if (stopping) {
        // A second request while the first is in progress: the operator wants out now.
        spdlog::warn("second {} during shutdown: forcing exit",
                     signal == SIGTERM ? "SIGTERM" : "SIGINT");
        std::_Exit(kExitFailure);
      }
      stopping = true;
      spdlog::info("{}: stopping", signal == SIGTERM ? "SIGTERM" : "SIGINT");
      notifier.stopping();
      // Stop on another thread so this one keeps answering signals (a second SIGTERM).
      stopper = std::thread([&] {
        (*daemon)->stop();
        stopped.store(true);
      });
    } else if (signal == SIGHUP && !stopping) {
      notifier.reloading();
      mvpd::Diagnostics reload_diagnostics;
      auto next = mvpd::config::load_rig_config(rig->source_file, reload_diagnostics);
      if (!next.ok()) {
        spdlog::error("SIGHUP: {} has problems, keeping the running configuration:\n{}",
                      rig->source_file, reload_diagnostics.format());
      } else {
        const std::string restart = (*daemon)->reload(next.value());
        spdlog::info("SIGHUP: reloaded {}{}", rig->source_file,
                     restart.empty() ? "" : "; " + restart);
      }
      notifier.ready();
    }
    if (!stopping) {
      (*daemon)->tick(notifier);
      if (const auto fatal = (*daemon)->fatal_error()) {
        spdlog::critical("{}", fatal->message);
        exit_code = mvpd::exit_status(*fatal);
        stopping = true;
        notifier.stopping();
        stopper = std::thread([&] {
          (*daemon)->stop();
          stopped.store(true);
        });
      }
    }
  }
  if (stopper.joinable()) stopper.join();
  daemon->reset();  // flushes and deletes the DDS writers
  spdlog::info("mvpd stopped");
  return exit_code;
}
