// The mvpd pipeline: capture -> ring -> inference worker -> DDS publisher, plus health, systemd
// notification and live reload. Owned and driven by service/mvpd/main.cpp:
//
//   main thread: SignalSet::wait() loop, calls tick() a few times a second, reload() on SIGHUP,
//                stop() on SIGTERM/SIGINT.
//   camera threads: owned by capture::CapturePipeline.
//   inference worker: one thread owned by Daemon (one per configured device; the rig YAML
//                names one device).
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "mvpd/base/result.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/service/latency.hpp"
#include "mvpd/service/notify.hpp"

namespace mvpd::capture {
class CapturePipeline;
}
namespace mvpd::inference {
class Pipeline;
}
namespace mvpd::transport {
class PosePublisher;
}

namespace mvpd::service {

struct DaemonOptions {
  // Test hook (mvpd --debug-stall-after N): after N frame sets the inference worker blocks until
  // stop(), as a hung GPU would, so tests can see the watchdog pings stop. -1: off.
  long stall_after_sets = -1;
};

struct Health {
  std::string state;            // starting, running, degraded, stopping
  std::string summary;          // one line, for STATUS= and the log
  bool frames_flowing = false;  // at least one frame set went through the whole pipeline
  bool worker_alive = false;    // the worker made progress within service.watchdog_s
};

class Daemon {
 public:
  // Builds every part from a validated rig: capture sources, the inference pipeline (loads and
  // validates the checkpoint), the DDS publisher. Starts nothing. Blocking (model load).
  // Errors: kInvalidInput for a checkpoint/model mismatch, kUnavailable when DDS cannot start.
  static Result<std::unique_ptr<Daemon>> create(const config::RigConfig& rig,
                                                const DaemonOptions& options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Publishes the skeleton, opens and starts the cameras, starts the worker. Blocking (device
  // I/O). Errors: a camera that cannot be opened.
  Status start();
  // Stops the cameras, lets the worker finish or drop the set in flight, joins it. Idempotent.
  // Returns within about one inference time plus 0.5 s.
  void stop();

  // Main thread, a few times a second: updates health, sends READY=1 once frames flow, STATUS=
  // on change, WATCHDOG=1 while the worker makes progress, logs and publishes health every
  // service.metrics_interval_s.
  void tick(SystemdNotifier& notifier);

  // Applies what can change live (score threshold, log level) from a re-read rig and returns a
  // sentence naming what needs a restart ("" when nothing). Main thread.
  std::string reload(const config::RigConfig& rig);

  Health health() const;
  // A fatal condition the worker hit (e.g. GPU out of memory): main should stop and exit 1.
  std::string fatal_error() const;

 private:
  Daemon(const config::RigConfig& rig, const DaemonOptions& options);
  void run_worker();
  void publish_status_and_log(bool log);

  config::RigConfig rig_;
  DaemonOptions options_;
  std::unique_ptr<capture::CapturePipeline> capture_;
  std::unique_ptr<inference::Pipeline> inference_;
  std::unique_ptr<transport::PosePublisher> publisher_;
  std::thread worker_;

  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::atomic<bool> stopping_{false};
  bool started_ = false;

  std::atomic<double> threshold_{0.1};
  std::atomic<std::int64_t> heartbeat_ns_{0};
  std::atomic<std::uint64_t> sets_in_{0};
  std::atomic<std::uint64_t> sets_inferred_{0};
  std::atomic<std::uint64_t> inference_errors_{0};
  std::atomic<std::uint64_t> frames_published_{0};
  std::atomic<std::uint64_t> publish_errors_{0};
  LatencyHistogram inference_latency_;
  LatencyHistogram end_to_end_latency_;
  LatencyHistogram preprocess_latency_, backbone_latency_, decoder_latency_;
  mutable std::mutex fatal_mutex_;
  std::string fatal_error_;

  // tick() state (main thread only)
  bool ready_sent_ = false;
  std::string last_status_;
  std::int64_t last_ping_ns_ = 0;
  std::int64_t last_metrics_ns_ = 0;
  std::int64_t last_status_publish_ns_ = 0;
  std::uint64_t last_metrics_inferred_ = 0;
  std::vector<std::uint64_t> last_camera_frames_;
};

}  // namespace mvpd::service
