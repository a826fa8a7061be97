// Health assessment and the monitor's systemd notifications, without cameras or a model: the
// state machine the daemon reports on its status topic, in its log and to systemd.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "mvpd/base/unique_fd.hpp"
#include "mvpd/service/health.hpp"

namespace mvpd::service {
namespace {

HealthInputs healthy_inputs() {
  HealthInputs in;
  in.now_ns = 10'000'000'000;
  in.worker_heartbeat_ns = in.now_ns - 100'000'000;
  in.watchdog_ns = 10'000'000'000;
  in.frames_flowing = true;
  in.cameras = {{"cam0", true, ""}, {"cam1", true, ""}};
  in.sets_in = 7;
  in.frames_published = 7;
  return in;
}

// Catches a camera that streams corrupt frames (a damaged recording replayed) leaving health at
// "running" (or "starting" when no set ever formed): its problem degrades the state and is named.
TEST(Health, CameraDeliveringBadFramesIsDegraded) {
  HealthInputs in = healthy_inputs();
  in.cameras[1].problem = "delivers bad frames (12 so far; last: checksum mismatch)";
  Health h = assess_health(in);
  EXPECT_EQ(h.state, HealthState::kDegraded);
  EXPECT_NE(h.reason.find("cam1 delivers bad frames"), std::string::npos) << h.reason;
  EXPECT_NE(h.summary.find("cam1 delivers bad frames"), std::string::npos) << h.summary;
  in.frames_flowing = false;
  EXPECT_EQ(assess_health(in).state, HealthState::kDegraded);
}

// Catches a wrong precedence between the states (stopping over degraded over starting) and a
// summary that stops naming the missing camera, which operators read in `systemctl status`.
TEST(Health, StatePrecedenceAndReasons) {
  HealthInputs in = healthy_inputs();
  Health h = assess_health(in);
  EXPECT_EQ(h.state, HealthState::kRunning);
  EXPECT_TRUE(h.reason.empty());
  EXPECT_EQ(h.summary.rfind("running: 2/2 cameras streaming", 0), 0u) << h.summary;

  in.frames_flowing = false;
  EXPECT_EQ(assess_health(in).state, HealthState::kStarting);

  in.cameras[1] = {"cam1", false, "lost (no frame for 2.0 s)"};
  h = assess_health(in);
  EXPECT_EQ(h.state, HealthState::kDegraded);
  EXPECT_NE(h.reason.find("cam1 lost (no frame for 2.0 s)"), std::string::npos) << h.reason;
  EXPECT_NE(h.summary.find("1/2 cameras streaming"), std::string::npos) << h.summary;

  in.stopping = true;
  EXPECT_EQ(assess_health(in).state, HealthState::kStopping);
  EXPECT_STREQ(to_string(HealthState::kDegraded), "degraded");
}

// Catches a watchdog that keeps pinging while the worker is stuck (systemd would never restart a
// hung forward pass) and one that stops pinging during shutdown.
TEST(Health, WorkerStallIsReported) {
  HealthInputs in = healthy_inputs();
  in.worker_heartbeat_ns = in.now_ns - in.watchdog_ns - 1;
  Health h = assess_health(in);
  EXPECT_FALSE(h.worker_alive);
  EXPECT_NE(h.summary.find("inference worker stalled"), std::string::npos);
  in.stopping = true;
  EXPECT_TRUE(assess_health(in).worker_alive);
}

// A datagram socket standing in for systemd's NOTIFY_SOCKET.
class NotifySocket {
 public:
  NotifySocket() {
    path_ = (std::filesystem::temp_directory_path() /
             ("mvpd-health-test-" + std::to_string(::getpid()) + ".sock"))
                .string();
    std::filesystem::remove(path_);
    fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    path_.copy(addr.sun_path, sizeof addr.sun_path - 1);
    EXPECT_EQ(::bind(fd_.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  }
  ~NotifySocket() {
    ::unsetenv("NOTIFY_SOCKET");
    std::filesystem::remove(path_);
  }
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    char buf[1024];
    for (;;) {
      const ssize_t n = ::recv(fd_.get(), buf, sizeof buf, 0);
      if (n <= 0) break;
      out.emplace_back(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  std::string path_;
  UniqueFd fd_;
};

int count(const std::vector<std::string>& messages, const std::string& prefix) {
  int n = 0;
  for (const auto& m : messages) n += m.rfind(prefix, 0) == 0;
  return n;
}

// Catches READY=1 sent before frames flow or more than once, STATUS= repeated without a change,
// and watchdog pings sent faster than once a second or while the worker is stalled.
TEST(HealthMonitor, NotifiesSystemdOnTransitions) {
  NotifySocket socket;
  SystemdNotifier notifier;
  ASSERT_TRUE(notifier.enabled());
  HealthMonitor monitor;
  HealthInputs in = healthy_inputs();
  in.frames_flowing = false;
  std::int64_t now = in.now_ns;

  monitor.update(assess_health(in), now, notifier);
  auto m = socket.drain();
  EXPECT_EQ(count(m, "READY=1"), 0);
  EXPECT_EQ(count(m, "STATUS=starting"), 1);
  EXPECT_EQ(count(m, "WATCHDOG=1"), 1);

  monitor.update(assess_health(in), now + 500'000'000, notifier);  // same status, 0.5 s later
  m = socket.drain();
  EXPECT_EQ(count(m, "STATUS="), 0);
  EXPECT_EQ(count(m, "WATCHDOG=1"), 0);

  in.frames_flowing = true;
  monitor.update(assess_health(in), now + 1'100'000'000, notifier);
  m = socket.drain();
  EXPECT_EQ(count(m, "READY=1"), 1);
  EXPECT_EQ(count(m, "STATUS=running"), 1);
  EXPECT_EQ(count(m, "WATCHDOG=1"), 1);
  EXPECT_TRUE(monitor.ready_sent());

  in.now_ns = now + 30'000'000'000;  // the worker's heartbeat is now 30 s old
  monitor.update(assess_health(in), in.now_ns, notifier);
  m = socket.drain();
  EXPECT_EQ(count(m, "READY=1"), 0);
  EXPECT_EQ(count(m, "WATCHDOG=1"), 0);
  EXPECT_EQ(count(m, "STATUS=running"), 1);  // the summary now says the worker stalled
}

}  // namespace
}  // namespace mvpd::service
