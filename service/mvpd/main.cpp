// mvpd: the multi-camera 3D pose daemon. See docs/service.md.
//
//   mvpd --config rig.yaml [--log-level L] [--check]
//
// Exit codes (base's one table, mvpd/base/exit_code.hpp): 0 clean stop, 2 bad configuration
// (nothing started), 1 runtime failure.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <optional>
#include <system_error>
#include <thread>

#include "mvpd/base/exit_code.hpp"
#include "mvpd/base/log.hpp"
#include "mvpd/cli/address_space.hpp"
#include "mvpd/cli/allocator.hpp"
#include "mvpd/cli/exit.hpp"
#include "mvpd/cli/openmp.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/cli/stop.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/service/check.hpp"
#include "mvpd/service/daemon.hpp"
#include "mvpd/service/notify.hpp"

MVPD_CLI_ADDRESS_SPACE_CHECK(mvpd);

namespace {

using mvpd::kExitBadInput;
using mvpd::kExitFailure;
using mvpd::kExitOk;

// Answers SIGTERM/SIGINT while the main thread is busy starting (model load, opening the
// cameras), which can take seconds: nothing is written yet, so the process exits at once. A
// SIGHUP meanwhile is remembered for the main loop. Owned by main, joined by finish().
class StartupSignalWatcher {
 public:
  explicit StartupSignalWatcher(mvpd::cli::SignalSet& signals)
      : thread_([this, &signals] { run(signals); }) {}
  ~StartupSignalWatcher() { finish(); }
  StartupSignalWatcher(const StartupSignalWatcher&) = delete;
  StartupSignalWatcher& operator=(const StartupSignalWatcher&) = delete;

  // Stops watching (the main loop reads the signals from here on); true when a SIGHUP came.
  bool finish() {
    done_.store(true);
    if (thread_.joinable()) thread_.join();
    return hup_.load();
  }

 private:
  void run(mvpd::cli::SignalSet& signals) {
    while (!done_.load()) {
      const auto signal = signals.wait(std::chrono::milliseconds(100));
      if (signal == SIGTERM || signal == SIGINT) {
        spdlog::info("{} during start-up: exiting before streaming",
                     signal == SIGTERM ? "SIGTERM" : "SIGINT");
        spdlog::shutdown();
        std::_Exit(kExitOk);
      }
      if (signal == SIGHUP) hup_.store(true);
    }
  }

  std::atomic<bool> done_{false};
  std::atomic<bool> hup_{false};
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  mvpd::cli::reexec_with_omp_wait_policy(argv);  // first: libgomp reads it when loaded
  mvpd::cli::tune_allocator_for_tensors();       // before any thread exists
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

  std::optional<StartupSignalWatcher> startup;
  try {
    startup.emplace(*signals);
  } catch (const std::system_error& e) {
    std::cerr << "mvpd: cannot create a thread (" << e.what()
              << "): the process's thread or memory limit (ulimit -u, -v) is too low\n";
    return kExitFailure;
  }

  if (check_only) {
    mvpd::service::CheckReport report;
    try {
      report = mvpd::service::check_rig(rig.value());
    } catch (const std::system_error& e) {
      std::cerr << "mvpd: " << config_path << ": cannot create a thread (" << e.what()
                << "): the process's thread or memory limit (ulimit -u, -v) is too low\n";
      return kExitFailure;
    }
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
  // A thread that cannot be created (ulimit -u or -v too low) throws std::system_error from
  // wherever it is started: one sentence and exit 1, not std::terminate.
  auto no_thread = [](const std::system_error& e) {
    spdlog::critical(
        "cannot start: cannot create a thread ({}): the process's thread or memory "
        "limit (ulimit -u, -v) is too low",
        e.what());
    return kExitFailure;
  };
  mvpd::Result<std::unique_ptr<mvpd::service::Daemon>> daemon =
      mvpd::make_error(mvpd::ErrorCode::kInternal, "not created");
  try {
    daemon = mvpd::service::Daemon::create(rig.value(), options);
  } catch (const std::system_error& e) {
    return no_thread(e);
  }
  if (!daemon.ok()) {
    spdlog::critical("{}", daemon.error().message);
    return mvpd::exit_status(daemon.error());
  }
  try {
    if (auto s = (*daemon)->start(); !s.ok()) {
      spdlog::critical("cannot start: {}", s.error().message);
      return mvpd::exit_status(s.error());
    }
  } catch (const std::system_error& e) {
    return no_thread(e);
  }
  spdlog::info("mvpd started: rig '{}', {} cameras", rig->name, rig->cameras.size());
  const bool hup_during_startup = startup->finish();
  startup.reset();

  int exit_code = kExitOk;
  bool stopping = false;
  std::thread stopper;
  std::atomic<bool> stopped{false};
  bool hup_handled = false;
  auto start_stopper = [&] {
    try {
      stopper = std::thread([&] {
        (*daemon)->stop();
        stopped.store(true);
      });
    } catch (const std::system_error&) {
      // No thread to be had: stop here (a second SIGTERM then waits for this one).
      (*daemon)->stop();
      stopped.store(true);
    }
  };
  while (!stopped.load()) {
    auto signal = signals->wait(std::chrono::milliseconds(250));
    if (!signal && hup_during_startup && !hup_handled) {
      hup_handled = true;
      signal = SIGHUP;
    }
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
      start_stopper();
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
        start_stopper();
      }
    }
  }
  if (stopper.joinable()) stopper.join();
  daemon->reset();  // flushes and deletes the DDS writers
  spdlog::info("mvpd stopped");
  return exit_code;
}
