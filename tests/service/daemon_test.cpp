// End-to-end tests of the mvpd daemon: real processes, real Cyclone DDS (inside scripts/test.sh's
// private network namespace), real signals, a real sd_notify socket, a small model on the CPU.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "mvpd_test/child.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/slowdown.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

const std::string kMvpd = MVPD_PATH;
const std::string kMvpctl = MVPCTL_PATH;

// A 3-camera synthetic rig (cameras of config/examples/synthetic-5cam.yaml) with the tiny model.
class DaemonTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One checkpoint for the whole suite: model init takes a few seconds.
    checkpoint_dir_ = new mvpd_test::TempDir();
    const std::string model =
        (fs::path(MVPD_SOURCE_DIR) / "tests/service/data/tiny-3view.yaml").string();
    auto r = mvpd_test::run({kMvpctl, "model", "init", "--model-config", model, "--seed", "3", "-o",
                             checkpoint_dir_->file("tiny.pth")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete checkpoint_dir_;
    checkpoint_dir_ = nullptr;
  }

  std::string write_rig(int domain, double watchdog_s = 10, double fps = 10,
                        const std::string& extra_service = "") {
    const fs::path examples = fs::path(MVPD_SOURCE_DIR) / "config/examples";
    std::ostringstream y;
    y << "rig: {name: e2e}\ncameras:\n";
    for (int i = 0; i < 3; ++i) {
      y << "  - {name: cam" << i << ", source: {type: synthetic, persons: 2, seed: 5, fps: " << fps
        << "}, calibration: {file: " << (examples / "synthetic-5cam.yaml").string() << "}}\n";
    }
    y << "sync: {ring_size: 2, ring_policy: latest}\n"
      << "inference:\n  model_config: "
      << (fs::path(MVPD_SOURCE_DIR) / "tests/service/data/tiny-3view.yaml").string()
      << "\n  checkpoint: " << checkpoint_dir_->file("tiny.pth")
      << "\n  score_threshold: 0.0\n  threads: 1\n"
      // These tests check the raw pipeline (every query at threshold 0); tracking has its own
      // test (demo_tracking_test.cpp).
      << "tracking: {enabled: false}\n"
      << "transport: {domain: " << domain << ", qos: {reliability: reliable, history_depth: 16}}\n"
      << "service: {log_level: info, watchdog_s: " << watchdog_s << ", metrics_interval_s: 1"
      << extra_service << "}\n";
    return dir_.write("rig.yaml", y.str());
  }

  static mvpd_test::TempDir* checkpoint_dir_;
  mvpd_test::TempDir dir_;
};
mvpd_test::TempDir* DaemonTest::checkpoint_dir_ = nullptr;

// The README's demo flow: mvpd on a synthetic rig, `mvpctl echo --json --count N` receives N
// frames with increasing sequence numbers, sane stamps and 15 joints per person; SIGTERM stops it
// with exit 0 within 2 s. Catches any break in capture -> inference -> DDS or in shutdown.
TEST_F(DaemonTest, StreamsPosesAndStopsCleanly) {
  const std::string rig = write_rig(151);
  mvpd_test::Child daemon({kMvpd, "--config", rig}, dir_.file("mvpd"));
  auto echo = mvpd_test::run({kMvpctl, "echo", "--json", "--count", "4", "--timeout", "120",
                              "--domain", "151", "--reliability", "reliable", "--history", "16"});
  ASSERT_EQ(echo.exit_code, 0) << echo.err << "\nmvpd:\n" << daemon.err();
  std::istringstream lines(echo.out);
  std::string line;
  std::int64_t last_seq = 0;
  int frames = 0;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    const json f = json::parse(line);
    EXPECT_GT(f["seq"].get<std::int64_t>(), last_seq);
    last_seq = f["seq"].get<std::int64_t>();
    EXPECT_EQ(f["rig"], "e2e");
    EXPECT_GT(f["stamp_ns"].get<std::int64_t>(), 0);
    EXPECT_GE(f["publish_ns"].get<std::int64_t>(), f["stamp_ns"].get<std::int64_t>());
    ASSERT_EQ(f["persons"].size(), 5u) << "threshold 0 keeps every query";
    for (const auto& p : f["persons"]) EXPECT_EQ(p["joints"].size(), 15u);
    ++frames;
  }
  EXPECT_EQ(frames, 4);
  ASSERT_TRUE(daemon.running()) << daemon.err();
  // The health line comes every metrics_interval_s (1 s); a fast machine may deliver the frames
  // sooner than that.
  for (int i = 0; i < 200 && daemon.err().find("health:") == std::string::npos; ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_NE(daemon.err().find("health:"), std::string::npos) << "no periodic health line";
  const auto t0 = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(5s * mvpd_test::kSlowdown);
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  ASSERT_TRUE(code.has_value()) << "mvpd did not stop after SIGTERM";
  EXPECT_EQ(*code, 0) << daemon.err();
  // The stop waits for the forward pass in flight (650 ms alone under TSan, over 1.3 s beside
  // other tests), hence the sanitizer trees' factor.
  EXPECT_LT(elapsed, 2s * mvpd_test::kSlowdown)
      << "took " << std::chrono::duration<double>(elapsed).count() << " s";
}

// A bad rig file makes mvpd exit 2 with the problems listed and nothing started.
TEST_F(DaemonTest, BadConfigExitsTwoBeforeStarting) {
  const std::string bad =
      dir_.write("bad.yaml", "cameras:\n  - name: a\n    source: {type: webcam}\n");
  auto r = mvpd_test::run({kMvpd, "--config", bad});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.yaml:3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing was started"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("mvpd started"), std::string::npos) << r.err;
  auto missing = mvpd_test::run({kMvpd, "--config", dir_.file("nope.yaml")});
  EXPECT_EQ(missing.exit_code, 2);
  auto flag = mvpd_test::run({kMvpd, "--config", bad, "--bogus"});
  EXPECT_EQ(flag.exit_code, 2);
}

// --check validates config, checkpoint and cameras and exits without streaming.
TEST_F(DaemonTest, CheckValidatesWithoutStreaming) {
  const std::string rig = write_rig(152);
  auto ok = mvpd_test::run({kMvpd, "--config", rig, "--check"});
  EXPECT_EQ(ok.exit_code, 0) << ok.out << ok.err;
  EXPECT_NE(ok.out.find("checkpoint"), std::string::npos) << ok.out;
  // A checkpoint that is not the model's fails the check with the file named.
  const std::string other = dir_.write("other.yaml", "x");
  std::string text = mvpd_test::run({"/bin/cat", rig}).out;
  const auto pos = text.find(checkpoint_dir_->file("tiny.pth"));
  text.replace(pos, checkpoint_dir_->file("tiny.pth").size(), other);
  const std::string bad_rig = dir_.write("bad-ckpt.yaml", text);
  auto bad = mvpd_test::run({kMvpd, "--config", bad_rig, "--check"});
  EXPECT_EQ(bad.exit_code, 2) << bad.out << bad.err;
  EXPECT_NE((bad.out + bad.err).find(other), std::string::npos) << bad.out << bad.err;
}

// A datagram socket standing in for systemd's NOTIFY_SOCKET.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    timeval tv{0, 100000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~NotifySocket() { close(fd_); }
  // One message, or "" after 100 ms.
  std::string receive() {
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }

 private:
  std::string path_;
  int fd_ = -1;
};

// sd_notify protocol: READY=1 once frames flow, STATUS= lines, WATCHDOG=1 pings — and the pings
// stop when the inference worker stalls. Catches a watchdog fed by a timer instead of by progress.
TEST_F(DaemonTest, NotifiesSystemdAndWatchdogFollowsProgress) {
  const std::string rig = write_rig(153, /*watchdog_s=*/2.0);
  NotifySocket notify(dir_.file("notify.sock"));
  mvpd_test::Child daemon({kMvpd, "--config", rig, "--debug-stall-after", "3"}, dir_.file("mvpd"),
                          {"NOTIFY_SOCKET=" + dir_.file("notify.sock"), "WATCHDOG_USEC=3000000"});
  bool ready = false, status = false, stalled_status = false;
  int pings_before_stall = 0;
  auto last_ping = std::chrono::steady_clock::now();
  std::chrono::duration<double> longest_gap{0};
  const auto deadline = std::chrono::steady_clock::now() + 150s;
  while (std::chrono::steady_clock::now() < deadline && daemon.running()) {
    const std::string m = notify.receive();
    const auto now = std::chrono::steady_clock::now();
    if (m.find("READY=1") != std::string::npos) ready = true;
    if (m.rfind("STATUS=", 0) == 0) status = true;
    if (m.find("inference worker stalled") != std::string::npos) stalled_status = true;
    if (m == "WATCHDOG=1") {
      if (!stalled_status) ++pings_before_stall;
      last_ping = now;
    }
    if (ready && now - last_ping > longest_gap) longest_gap = now - last_ping;
    if (stalled_status && longest_gap > 4s) break;
  }
  EXPECT_TRUE(ready) << daemon.err();
  EXPECT_TRUE(status);
  EXPECT_GT(pings_before_stall, 0) << "no WATCHDOG=1 while healthy";
  EXPECT_TRUE(stalled_status) << "STATUS never reported the stall\n" << daemon.err();
  EXPECT_GT(longest_gap, 4s) << "pings went on while the worker was stalled";
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(5s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.err();
}

// SIGHUP re-reads the file: live settings apply, the rest is named as needing a restart, and a
// broken file keeps the running configuration. A second SIGTERM forces an exit.
TEST_F(DaemonTest, ReloadOnSighup) {
  const std::string rig = write_rig(154);
  mvpd_test::Child daemon({kMvpd, "--config", rig}, dir_.file("mvpd"));
  // Wait until it runs (the health line appears every second once started).
  for (int i = 0; i < 1200 && daemon.err().find("mvpd started") == std::string::npos; ++i)
    std::this_thread::sleep_for(50ms);
  ASSERT_NE(daemon.err().find("mvpd started"), std::string::npos) << daemon.err();
  std::string text = mvpd_test::run({"/bin/cat", rig}).out;
  text.replace(text.find("score_threshold: 0.0"), 20, "score_threshold: 0.5");
  text.replace(text.find("domain: 154"), 11, "domain: 155");
  dir_.write("rig.yaml", text);
  daemon.signal(SIGHUP);
  for (int i = 0; i < 200 && daemon.err().find("SIGHUP: reloaded") == std::string::npos; ++i)
    std::this_thread::sleep_for(50ms);
  const std::string log = daemon.err();
  EXPECT_NE(log.find("score threshold 0 -> 0.5"), std::string::npos) << log;
  EXPECT_NE(log.find("transport"), std::string::npos) << log;
  EXPECT_NE(log.find("need a restart"), std::string::npos) << log;
  dir_.write("rig.yaml", "cameras: [\n");
  daemon.signal(SIGHUP);
  for (int i = 0;
       i < 200 && daemon.err().find("keeping the running configuration") == std::string::npos; ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_NE(daemon.err().find("keeping the running configuration"), std::string::npos);
  ASSERT_TRUE(daemon.running());
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(5s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.err();
}

// Faults: a GigE camera that disappears makes the rig degraded (the status names it), and the
// rig recovers by itself when the camera comes back. Real GVCP/GVSP over loopback with Aravis's
// fake camera. Catches a camera loss that hangs or kills the daemon, or that is never retried.
TEST_F(DaemonTest, CameraLossDegradesAndRecovers) {
  const std::string rig = dir_.write("gige.yaml", R"(rig: {name: fault}
cameras:
  - name: fake0
    source: {type: gige, address: 127.0.0.1, pixel_format: mono8, width: 512, height: 512, fps: 10}
    calibration:
      K: [[500, 0, 256], [0, 500, 256], [0, 0, 1]]
      R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
      t: [0, 1000, 4000]
transport: {domain: 156}
service: {metrics_interval_s: 1}
)");
  auto start_fake = [&](const std::string& tag) {
    auto fake = std::make_unique<mvpd_test::Child>(
        std::vector<std::string>{kMvpctl, "fake-gige", "--address", "127.0.0.1"}, dir_.file(tag));
    for (int i = 0; i < 200 && fake->out().find("serving") == std::string::npos; ++i)
      std::this_thread::sleep_for(25ms);
    return fake;
  };
  auto fake = start_fake("fake1");
  ASSERT_NE(fake->out().find("serving"), std::string::npos) << fake->err();
  NotifySocket notify(dir_.file("notify.sock"));
  mvpd_test::Child daemon({kMvpd, "--config", rig}, dir_.file("mvpd"),
                          {"NOTIFY_SOCKET=" + dir_.file("notify.sock")});
  auto wait_status = [&](const std::string& needle, std::chrono::seconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < deadline && daemon.running()) {
      const std::string m = notify.receive();
      if (m.rfind("STATUS=", 0) == 0 && m.find(needle) != std::string::npos) return m;
    }
    return std::string();
  };
  ASSERT_FALSE(wait_status("running", 60s).empty()) << daemon.err();
  fake.reset();  // SIGKILL: the camera vanishes mid-stream
  const std::string degraded = wait_status("degraded", 30s);
  ASSERT_FALSE(degraded.empty()) << daemon.err();
  EXPECT_NE(degraded.find("fake0"), std::string::npos) << degraded;
  ASSERT_TRUE(daemon.running());
  fake = start_fake("fake2");
  EXPECT_FALSE(wait_status("running", 60s).empty()) << "no recovery\n" << daemon.err();
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(5s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.err();
}

// The unit file is valid for systemd as checked in and as cmake --install writes it (ExecStart
// rewritten to the installed binary). Catches typos in directives and hardening options.
TEST(SystemdUnit, Verifies) {
  if (!fs::exists("/usr/bin/systemd-analyze")) GTEST_SKIP() << "systemd-analyze not installed";
  const std::string unit = (fs::path(MVPD_SOURCE_DIR) / "systemd/mvpd.service").string();
  auto checked_in = mvpd_test::run({"/usr/bin/systemd-analyze", "verify", unit});
  EXPECT_EQ(checked_in.exit_code, 0) << checked_in.err;
  EXPECT_EQ(checked_in.err, "") << "systemd-analyze verify is not clean";
  const std::string installed = (fs::path(MVPD_BINARY_DIR) / "service/mvpd.service").string();
  std::string text = mvpd_test::run({"/bin/cat", installed}).out;
  ASSERT_NE(text.find("ExecStart="), std::string::npos);
  // Point ExecStart at the built binary (the install location does not exist in a test).
  const auto begin = text.find("ExecStart=") + 10;
  text.replace(begin, text.find(' ', begin) - begin, kMvpd);
  mvpd_test::TempDir dir;
  auto as_installed =
      mvpd_test::run({"/usr/bin/systemd-analyze", "verify", dir.write("mvpd.service", text)});
  EXPECT_EQ(as_installed.exit_code, 0) << as_installed.err;
  EXPECT_EQ(as_installed.err, "") << as_installed.err;
}

}  // namespace
