// mvpd::cli, the code mvpd and the three mvpctl programs share: exit statuses from base's one
// table, load_rig_or_report, the signal-fed stop token, percentile, atomic output.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "mvpd/cli/exit.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/cli/percentile.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/cli/stop.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/rigs.hpp"

namespace mvpd::cli {
namespace {

using namespace std::chrono_literals;

// The exit status fail() ends a command with.
int status_of_fail(const Error& e) {
  try {
    fail(e);
  } catch (const CLI::RuntimeError& r) {
    return r.get_exit_code();
  }
  return -1;
}

// Every command takes its exit status from the one table: catches a command's own mapping
// drifting again (mvpctl train used to exit 2, "bad input", on a timeout or an unavailable peer).
TEST(CliExit, FailUsesTheExitStatusTable) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(status_of_fail({ErrorCode::kInvalidInput, "x"}), 2);
  EXPECT_EQ(status_of_fail({ErrorCode::kNotFound, "x"}), 2);
  EXPECT_EQ(status_of_fail({ErrorCode::kTimeout, "x"}), 1);
  EXPECT_EQ(status_of_fail({ErrorCode::kUnavailable, "x"}), 1);
  EXPECT_EQ(status_of_fail({ErrorCode::kIo, "x"}), 1);
  EXPECT_EQ(status_of_fail({ErrorCode::kResourceExhausted, "x"}), 1);
  EXPECT_EQ(status_of_fail({ErrorCode::kInternal, "x"}), 1);
  EXPECT_EQ(status_of_fail({ErrorCode::kCancelled, "x"}), 0);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("mvpctl: x\n"), std::string::npos) << err;
}

// One line "<program>: <context>: <message>": catches a lost context or program name.
TEST(CliExit, FailPrintsOneLineWithContext) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(status_of_fail({ErrorCode::kTimeout, "no answer"}), 1);
  try {
    fail(Error{ErrorCode::kIo, "disk full"}, "--json out.json");
  } catch (const CLI::RuntimeError&) {
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "mvpctl: no answer\nmvpctl: --json out.json: disk full\n");
}

// One convention (a fraction) and numpy's linear interpolation: catches a caller's percent
// (50 for the median) being taken as a fraction, and an off-by-one in the rank.
TEST(CliPercentile, FractionWithLinearInterpolation) {
  const std::vector<double> v = {4, 1, 3, 2};  // unsorted on purpose
  EXPECT_DOUBLE_EQ(percentile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.99), 3.97);
  EXPECT_DOUBLE_EQ(percentile(v, 50), 4.0);  // clamped, never past the largest sample
  EXPECT_DOUBLE_EQ(percentile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(percentile({7}, 0.99), 7.0);
}

// A bad rig: every diagnostic with its place, then one summary line with the flag and the
// consequence; a good rig loads. Catches a report that drops problems or the file's name.
TEST(CliRig, ReportsEveryProblemOnce) {
  mvpd_test::TempDir dir;
  const std::string bad = dir.write("bad.yaml",
                                    "rig: {name: x}\ncameras:\n  - name: a\n    source: {type: "
                                    "webcam}\n    fsp: 3\n");
  testing::internal::CaptureStderr();
  auto rig = load_rig_or_report(bad, "--config", "nothing was started");
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_FALSE(rig.has_value());
  EXPECT_NE(err.find("bad.yaml:4:"), std::string::npos) << err;
  EXPECT_NE(err.find("bad.yaml:5:"), std::string::npos) << err;
  EXPECT_NE(err.find("mvpctl: --config " + bad + ": "), std::string::npos) << err;
  EXPECT_NE(err.find(" problems; nothing was started\n"), std::string::npos) << err;

  testing::internal::CaptureStderr();
  EXPECT_THROW(load_rig_or_fail(dir.file("missing.yaml")), CLI::RuntimeError);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("missing.yaml"), std::string::npos);

  const std::string good = dir.write("good.yaml", mvpd_test::kMinimalRig);
  auto ok = load_rig_or_report(good);
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->name, "unit");
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Output files are whole or untouched, "-" is stdout, and a failed write is a runtime failure
// (1), not bad input. Catches a half-written target or a leftover temporary.
TEST(CliOutput, AtomicFileOrStdout) {
  mvpd_test::TempDir dir;
  const std::string path = dir.file("out.json");
  write_output(path, "{\"a\": 1}\n", "--json");
  EXPECT_EQ(slurp(path), "{\"a\": 1}\n");

  testing::internal::CaptureStdout();
  write_output("-", "to stdout\n");
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "to stdout\n");

  testing::internal::CaptureStderr();
  int status = -1;
  try {
    write_output(dir.file("no/such/dir/out.json"), "x", "--json");
  } catch (const CLI::RuntimeError& e) {
    status = e.get_exit_code();
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(status, 1);
  EXPECT_NE(err.find("mvpctl: --json: cannot create"), std::string::npos) << err;
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1) << "only out.json, no temporary left behind";
}

// wait_until times out without a stop and returns at once after one; callbacks run once, and a
// callback registered after the stop runs immediately. Catches a lost wake-up.
TEST(CliStopToken, WaitCallbacksAndLateRegistration) {
  StopToken token;
  EXPECT_FALSE(token.stop_requested());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(token.wait_until(t0 + 20ms));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 20ms);

  std::atomic<int> runs{0};
  StopCallback early(token, [&] { ++runs; });
  std::thread stopper([&] {
    std::this_thread::sleep_for(20ms);
    token.request_stop();
    token.request_stop();  // only the first does anything
  });
  EXPECT_TRUE(token.wait_until(std::chrono::steady_clock::now() + 10s));
  stopper.join();
  EXPECT_TRUE(token.stop_requested());
  EXPECT_EQ(runs.load(), 1);
  StopCallback late(token, [&] { runs += 10; });
  EXPECT_EQ(runs.load(), 11);
}

// ~StopCallback waits for its running callback, so the callback may use objects that die right
// after it (the reader it interrupts). Catches a use-after-free race on shutdown.
TEST(CliStopToken, CallbackDestructorWaitsForRunningCallback) {
  StopToken token;
  std::atomic<bool> entered{false}, finished{false};
  auto cb = std::make_unique<StopCallback>(token, [&] {
    entered = true;
    std::this_thread::sleep_for(100ms);
    finished = true;
  });
  std::thread stopper([&] { token.request_stop(); });
  while (!entered) std::this_thread::yield();
  cb.reset();  // must block until the callback has returned
  EXPECT_TRUE(finished.load());
  stopper.join();
}

// A signal becomes a stop request, and the owner's destructor ends its thread without a signal
// of its own. Catches a signal that never reaches the token, and a destructor that hangs.
TEST(CliSignalStop, SigtermRequestsStop) {
  auto stop = SignalStop::start();
  ASSERT_TRUE(stop.ok()) << stop.error().message;
  StopToken& token = (*stop)->token();
  EXPECT_FALSE(token.wait_until(std::chrono::steady_clock::now() + 20ms));
  ::kill(::getpid(), SIGTERM);  // blocked in every thread: only the signalfd sees it
  EXPECT_TRUE(token.wait_until(std::chrono::steady_clock::now() + 10s));
  const auto t0 = std::chrono::steady_clock::now();
  stop.value().reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
}

// The destructor also returns promptly when no signal ever came.
TEST(CliSignalStop, DestructorWithoutSignal) {
  auto stop = SignalStop::start();
  ASSERT_TRUE(stop.ok()) << stop.error().message;
  const auto t0 = std::chrono::steady_clock::now();
  stop.value().reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
}

// SignalSet::wait: nullopt on timeout, the signal's number when one is pending (mvpd tells
// SIGHUP from SIGTERM by it).
TEST(CliSignalSet, WaitReturnsTheSignal) {
  auto set = SignalSet::open({SIGHUP});
  ASSERT_TRUE(set.ok()) << set.error().message;
  EXPECT_FALSE(set->wait(10ms).has_value());
  ::kill(::getpid(), SIGHUP);
  auto sig = set->wait(10s);
  ASSERT_TRUE(sig.has_value());
  EXPECT_EQ(*sig, SIGHUP);
}

}  // namespace
}  // namespace mvpd::cli
