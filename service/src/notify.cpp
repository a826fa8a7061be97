#include "mvpd/service/notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>

namespace mvpd::service {

SystemdNotifier::SystemdNotifier() {
  enabled_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  uint64_t usec = 0;
  // unset_environment=0: children (none) would inherit; keeps the values visible for logging.
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    watchdog_ = std::chrono::microseconds(usec);
  }
}

void SystemdNotifier::send(const std::string& message) {
  if (enabled_) sd_notify(0, message.c_str());
}

void SystemdNotifier::ready() {
  send("READY=1");
}
void SystemdNotifier::status(const std::string& line) {
  send("STATUS=" + line);
}
void SystemdNotifier::watchdog() {
  send("WATCHDOG=1");
}
void SystemdNotifier::stopping() {
  send("STOPPING=1");
}
void SystemdNotifier::reloading() {
  send("RELOADING=1");
}

}  // namespace mvpd::service
