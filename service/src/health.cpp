#include "mvpd/service/health.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

namespace mvpd::service {

const char* to_string(HealthState state) {
  switch (state) {
    case HealthState::kStarting:
      return "starting";
    case HealthState::kRunning:
      return "running";
    case HealthState::kDegraded:
      return "degraded";
    case HealthState::kStopping:
      return "stopping";
  }
  return "?";
}

Health assess_health(const HealthInputs& in) {
  Health h;
  h.worker_alive = in.stopping || (in.now_ns - in.worker_heartbeat_ns) < in.watchdog_ns;
  h.frames_flowing = in.frames_flowing;
  std::string missing;
  int streaming = 0;
  std::string troubled;
  for (const auto& c : in.cameras) {
    if (c.streaming) {
      ++streaming;
      if (!c.problem.empty()) troubled += (troubled.empty() ? "" : ", ") + c.name + " " + c.problem;
    } else {
      missing += (missing.empty() ? "" : ", ") + c.name + " " + c.detail;
    }
  }
  if (in.stopping) {
    h.state = HealthState::kStopping;
    h.reason = "stopping";
  } else if (!missing.empty()) {
    h.state = HealthState::kDegraded;
    h.reason = "missing: " + missing;
  } else if (!troubled.empty()) {
    h.state = HealthState::kDegraded;
    h.reason = troubled;
  } else if (!h.frames_flowing) {
    h.state = HealthState::kStarting;
    h.reason = "no frame set has been published yet";
  } else {
    h.state = HealthState::kRunning;
  }
  char line[512];
  std::snprintf(line, sizeof line,
                "%s: %d/%zu cameras streaming, %llu sets, %llu published, inference p50 %.0f ms",
                to_string(h.state), streaming, in.cameras.size(),
                static_cast<unsigned long long>(in.sets_in),
                static_cast<unsigned long long>(in.frames_published), in.inference_p50_ms);
  h.summary = line;
  if (!missing.empty()) h.summary += "; missing: " + missing;
  if (!troubled.empty()) h.summary += "; " + troubled;
  if (!h.worker_alive) {
    h.summary += "; inference worker stalled";
    if (h.reason.empty()) h.reason = "inference worker stalled";
  }
  return h;
}

void HealthMonitor::update(const Health& h, std::int64_t now_ns, SystemdNotifier& notifier) {
  if (!ready_sent_ && h.frames_flowing) {
    notifier.ready();
    ready_sent_ = true;
    spdlog::info("frames flow: ready");
  }
  if (h.summary != last_summary_) {
    notifier.status(h.summary);
    // Routine counter changes while running are not news; state changes and problems are.
    if (h.state != HealthState::kRunning || !have_state_ || last_state_ != HealthState::kRunning) {
      spdlog::info("status: {}", h.summary);
    }
    last_summary_ = h.summary;
  }
  have_state_ = true;
  last_state_ = h.state;
  if (h.worker_alive && now_ns - last_ping_ns_ >= 1'000'000'000) {
    notifier.watchdog();
    last_ping_ns_ = now_ns;
  }
}

}  // namespace mvpd::service
