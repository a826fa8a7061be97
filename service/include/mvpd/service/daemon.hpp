// The mvpd pipeline: capture -> ring -> inference worker (model, then tracker when
// rig.tracking.enabled) -> DDS publisher, plus health, systemd notification and live reload. Owned
// and driven by service/mvpd/main.cpp:
//
//   main thread: signal loop, calls tick() a few times a second, reload() on SIGHUP, stop() on
//                SIGTERM/SIGINT.
//   camera threads: owned by capture::CapturePipeline.
//   inference worker: one thread owned by InferenceWorker (service/src/inference_worker.hpp),
//                owned by Daemon.
// The parts: InferenceWorker (pop, run, publish, its counters), HealthMonitor (health.hpp: the
// enum state and systemd notifications), config::restart_needed() (beside the schema: which
// changed fields apply live and which need a restart).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/service/health.hpp"
#include "mvpd/service/notify.hpp"

namespace mvpd::capture {
class CapturePipeline;
}
namespace mvpd::inference {
class Pipeline;
}
namespace mvpd::transport {
class PosePublisher;
class FramePublisher;
class FrameSubscriber;
}
namespace mvpd::http {
class HttpServer;
class MetricsWriter;
struct Response;
}  // namespace mvpd::http

namespace mvpd::service {

class InferenceWorker;
class PreviewEncoder;
class FrameForwarder;
class DdsSource;

struct DaemonOptions {
  // Test hook (mvpd --debug-stall-after N): after N frame sets the inference worker blocks until
  // stop(), as a hung GPU would, so tests can see the watchdog pings stop. -1: off.
  long stall_after_sets = -1;
};

class Daemon {
 public:
  // Builds every part from a validated rig: capture sources, the inference pipeline (loads and
  // validates the checkpoint), the tracker (rig.tracking), the DDS publisher. Starts nothing.
  // Blocking (model load). Errors: kInvalidInput for a checkpoint/model mismatch or a
  // tracking.num_joints other than the model's output joints, kUnavailable when DDS cannot
  // start.
  static Result<std::unique_ptr<Daemon>> create(const config::RigConfig& rig,
                                                const DaemonOptions& options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Publishes the skeleton, binds the HTTP endpoints (service.http.listen), opens and starts
  // the cameras, starts the worker. Blocking (device I/O). Errors: a camera that cannot be
  // opened; kUnavailable when the HTTP address cannot be bound (in use, not local).
  Status start();
  // Stops the cameras, lets the worker finish or drop the set in flight, joins it. Idempotent.
  // Returns within about one inference time plus 0.5 s.
  void stop();

  // Main thread, a few times a second: updates health, sends READY=1 once frames flow, STATUS=
  // on change, WATCHDOG=1 while the worker makes progress, logs and publishes health every
  // service.metrics_interval_s.
  void tick(SystemdNotifier& notifier);

  // Applies what can change live (score threshold, log level, service periods) from a re-read
  // rig and returns a sentence naming what needs a restart ("" when nothing). Main thread.
  std::string reload(const config::RigConfig& rig);

  Health health() const;
  // The port GET /healthz and /metrics are served on after start() (0: service.http.listen is
  // ""). Any thread.
  int http_port() const;
  // A fatal condition the worker hit (inference out of memory: kResourceExhausted), or another
  // mvpd found publishing this rig that started first (kUnavailable, found by start() or
  // tick()): main stops and exits with exit_status(code). nullopt while running normally.
  // Thread-safe for the worker's part; the duplicate is set and read on the main thread.
  std::optional<Error> fatal_error() const;

 private:
  Daemon(const config::RigConfig& rig, const DaemonOptions& options);
  void publish_status_and_log(bool log);
  HealthInputs health_inputs() const;

  // The HTTP endpoints (service/src/http_endpoints.cpp). The handlers run on the server's
  // worker threads and only read: atomics and the parts' own locked stats().
  Status start_http();
  http::Response healthz() const;
  void write_metrics(http::MetricsWriter& w) const;

  // Looks at DDS discovery for other publishers of this rig (transport::WriterIdentity in their
  // user data). Unless transport.allow_redundant_publishers, returns kUnavailable naming the
  // other instance when this one started later; logs the others once. Main thread.
  Status check_duplicate_publishers();

  config::RigConfig rig_;
  DaemonOptions options_;
  // Polled by the inference pipeline between stages: a shutdown drops the set in flight.
  std::atomic<bool> cancel_inference_{false};
  bool started_ = false;
  // Set by stop() (possibly on another thread than tick()'s), read by health().
  std::atomic<bool> stopping_{false};
  // Declaration order is destruction order in reverse: the worker (which borrows the others)
  // goes first.
  // Remote cameras (source: dds): the reader of the frames topic, whose channels the DdsSources
  // in capture_ borrow (so it is declared before capture_ and outlives it). Null without any.
  std::unique_ptr<transport::FrameSubscriber> frame_subscriber_;
  std::vector<const DdsSource*> remote_;  // per camera index; null for local cameras
  std::unique_ptr<capture::CapturePipeline> capture_;
  // Capture node (service.role: capture): the frames writer and the worker's forwarder.
  std::unique_ptr<transport::FramePublisher> frame_publisher_;
  std::unique_ptr<FrameForwarder> forwarder_;
  std::unique_ptr<inference::Pipeline> inference_;
  std::unique_ptr<transport::PosePublisher> publisher_;
  std::unique_ptr<PreviewEncoder> preview_;  // rig service.preview; null when off
  std::unique_ptr<InferenceWorker> worker_;
  // Last: stopped (joined) first, before the parts its handlers read go away.
  std::unique_ptr<http::HttpServer> http_;
  std::int64_t start_ns_ = 0;

  // What the status topic last reported per camera and for inference (rates over the health
  // interval), kept for /metrics. Written by tick() (main thread), read by HTTP handlers.
  mutable std::mutex rates_mutex_;
  std::vector<float> camera_fps_;
  float inference_fps_ = 0;

  // tick() state (main thread only)
  HealthMonitor monitor_;
  std::int64_t last_metrics_ns_ = 0;
  std::int64_t last_status_publish_ns_ = 0;
  std::uint64_t last_metrics_inferred_ = 0;
  std::vector<std::uint64_t> last_camera_frames_;
  std::optional<Error> duplicate_;           // set by tick(): another instance came first
  std::vector<std::string> peers_reported_;  // writer GUIDs already logged
};

}  // namespace mvpd::service
