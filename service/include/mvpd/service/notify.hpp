// systemd service notification (sd_notify(3)): READY=1, STATUS=, WATCHDOG=1, STOPPING=1.
// A no-op when NOTIFY_SOCKET is unset (not started by systemd), so the daemon runs the same way
// by hand. Thread-safe: sd_notify opens its own datagram socket per call.
#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace mvpd::service {

class SystemdNotifier {
 public:
  SystemdNotifier();

  bool enabled() const { return enabled_; }
  // The watchdog period systemd expects pings within (WATCHDOG_USEC), if it enabled one.
  std::optional<std::chrono::microseconds> watchdog_interval() const { return watchdog_; }

  void ready();
  void status(const std::string& line);
  void watchdog();
  void stopping();
  void reloading();

 private:
  void send(const std::string& message);
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
};

}  // namespace mvpd::service
