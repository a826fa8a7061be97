// Health of the running pipeline as one enum state with its reason, and the monitor that turns
// successive assessments into systemd notifications (READY once, STATUS on change, WATCHDOG while
// the inference worker makes progress). Pure logic over plain inputs: it knows nothing of
// cameras, models or DDS, so it is tested without any of them.
//
// Thread context: assess_health() is a pure function (any thread); HealthMonitor is used by the
// daemon's main thread only. Nothing here blocks or fails.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mvpd/service/notify.hpp"

namespace mvpd::service {

enum class HealthState {
  kStarting,  // cameras up, no frame set has gone through the whole pipeline yet
  kRunning,   // every camera streams and frames flow
  kDegraded,  // a camera is not streaming or delivers bad frames (the rest of the rig runs on)
  kStopping,  // shutdown requested
};
// "starting", "running", "degraded", "stopping": the words of the status topic and the log.
const char* to_string(HealthState state);

struct CameraHealth {
  std::string name;
  bool streaming = false;
  std::string detail;  // "lost (no frame for 2.0 s)" when not streaming; shown in the summary
  // A streaming camera's recent trouble ("bad frames: ..."), "" when none: degrades the state.
  std::string problem;
};

// What the assessment looks at, sampled by the caller at one instant.
struct HealthInputs {
  bool stopping = false;
  std::int64_t now_ns = 0;
  std::int64_t worker_heartbeat_ns = 0;  // last time the inference worker made progress
  std::int64_t watchdog_ns = 0;          // service.watchdog_s
  bool frames_flowing = false;           // at least one frame set went through the whole pipeline
  std::vector<CameraHealth> cameras;
  std::uint64_t sets_in = 0;
  std::uint64_t frames_published = 0;
  double inference_p50_ms = 0;
};

struct Health {
  HealthState state = HealthState::kStarting;
  std::string summary;  // one line, for STATUS= and the log
  std::string reason;   // why the state is not kRunning ("" when running)
  bool frames_flowing = false;
  bool worker_alive = false;  // the worker made progress within service.watchdog_s
};

Health assess_health(const HealthInputs& in);

class HealthMonitor {
 public:
  // Sends READY=1 the first time frames flow, STATUS=<summary> when it changes, and WATCHDOG=1
  // at most once a second while the worker is alive (a hung forward pass stops the pings so
  // systemd restarts the service). Logs state changes.
  void update(const Health& health, std::int64_t now_ns, SystemdNotifier& notifier);

  bool ready_sent() const { return ready_sent_; }
  HealthState last_state() const { return last_state_; }

 private:
  bool ready_sent_ = false;
  bool have_state_ = false;
  HealthState last_state_ = HealthState::kStarting;
  std::string last_summary_;
  std::int64_t last_ping_ns_ = 0;
};

}  // namespace mvpd::service
