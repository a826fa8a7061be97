// mvpctl as executables behind one name: the light mvpctl (no LibTorch, OpenCV, Aravis) runs
// its helpers (here mvpctl-capture and mvpctl-model) for their subcommands, git-style. Run inside
// scripts/test.sh's network namespace (record starts camera threads, fake-gige binds loopback).
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "commands.hpp"
#include "mvpd_test/child.hpp"
#include "mvpd_test/process.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using mvpd::cli::kCommands;

const std::string kMvpctl = MVPCTL_PATH;

bool delegated(const mvpd::cli::CommandInfo& c) {
  return std::string(c.program) != "mvpctl";
}

bool available(const mvpd::cli::CommandInfo& c) {
#ifndef MVPD_HAVE_FAKE_GIGE
  if (std::string(c.name) == "fake-gige") return false;
#endif
  return true;
}

// `mvpctl --help` lists every subcommand of all three programs with its one-line description:
// catches a helper's subcommand that users cannot discover from mvpctl.
TEST(Mvpctl, HelpListsEverySubcommand) {
  auto r = mvpd_test::run({kMvpctl, "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const auto& c : kCommands) {
    if (!available(c)) continue;
    EXPECT_NE(r.out.find(std::string("  ") + c.name + " "), std::string::npos) << c.name;
    EXPECT_NE(r.out.find(c.description), std::string::npos) << c.name;
  }
}

// `mvpctl <sub> --help` of a delegated subcommand is the helper's real help (its options), with
// mvpctl's name in the usage line, and exit 0: catches the light mvpctl answering with its stub.
TEST(Mvpctl, DelegatedHelpIsTheHelpersOwn) {
  for (const auto& c : kCommands) {
    if (!delegated(c) || !available(c)) continue;
    auto r = mvpd_test::run({kMvpctl, c.name, "--help"});
    EXPECT_EQ(r.exit_code, 0) << c.name << ": " << r.err;
    EXPECT_NE(r.out.find("Usage: " + kMvpctl + " " + c.name), std::string::npos) << c.name << ":\n"
                                                                                 << r.out;
    EXPECT_NE(r.out.find("-h,--help"), std::string::npos) << c.name << ":\n" << r.out;
  }
  auto infer = mvpd_test::run({kMvpctl, "--log-level", "warn", "infer", "--help"});
  EXPECT_EQ(infer.exit_code, 0) << infer.err;
  EXPECT_NE(infer.out.find("--model-config"), std::string::npos) << infer.out;
  auto plot = mvpd_test::run({kMvpctl, "train", "plot", "--help"});
  EXPECT_EQ(plot.exit_code, 0) << plot.err;
  EXPECT_NE(plot.out.find("metrics.jsonl"), std::string::npos) << plot.out;
}

// The helper's exit status and stderr come back unchanged through mvpctl: usage errors 2, a
// missing recording 2 (not found), from the helper's own parser and code.
TEST(Mvpctl, HelperExitStatusPassesThrough) {
  auto usage = mvpd_test::run({kMvpctl, "infer", "--bogus"});
  EXPECT_EQ(usage.exit_code, 2) << usage.err;
  auto missing = mvpd_test::run({kMvpctl, "replay-info", "/nonexistent/recording"});
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
  EXPECT_NE(missing.err.find("mvpctl: "), std::string::npos) << missing.err;
  auto version = mvpd_test::run({kMvpctl, "--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out.rfind("mvpctl ", 0), 0u) << version.out;
}

// The LibTorch programs run libgomp with passive waiting unless the user chose a policy
// (mvpd/cli/openmp.hpp): catches a re-execution that loses the policy (spinning OpenMP threads
// collapse inference beside any other busy process), loops, or overrides the user's setting.
TEST(Mvpctl, LibTorchProgramsWaitPassivelyUnlessTheUserChose) {
  const std::string model =
      std::string(MVPD_SOURCE_DIR) + "/config/examples/models/demo-r18-5view.yaml";
  const std::vector<std::string> bench = {kMvpctl + "-model", "bench", "--model-config", model,
                                          "--views",          "1",     "--iterations",   "1",
                                          "--width",          "64",    "--height",       "48"};
  auto with_env = [&](std::vector<std::string> env) {
    env.insert(env.begin(), {"/usr/bin/env", "-u", "OMP_WAIT_POLICY"});
    env.insert(env.end(), bench.begin(), bench.end());
    return mvpd_test::run(env);
  };
  auto unset = with_env({});
  EXPECT_EQ(unset.exit_code, 0) << unset.err;
  EXPECT_NE(unset.out.find("OMP_WAIT_POLICY=PASSIVE"), std::string::npos) << unset.out;
  auto chosen = with_env({"OMP_WAIT_POLICY=ACTIVE"});
  EXPECT_EQ(chosen.exit_code, 0) << chosen.err;
  EXPECT_NE(chosen.out.find("OMP_WAIT_POLICY=ACTIVE"), std::string::npos) << chosen.out;
  // Through the light mvpctl, which sets it before executing its sibling.
  std::vector<std::string> via = {"/usr/bin/env", "-u", "OMP_WAIT_POLICY", kMvpctl};
  via.insert(via.end(), bench.begin() + 1, bench.end());
  auto dispatched = mvpd_test::run(via);
  EXPECT_EQ(dispatched.exit_code, 0) << dispatched.err;
  EXPECT_NE(dispatched.out.find("OMP_WAIT_POLICY=PASSIVE"), std::string::npos) << dispatched.out;
}

// Without its helpers beside it, mvpctl still runs its own subcommands and says in one sentence
// which program is missing (exit 1, a runtime failure): catches a crash or a silent exit.
TEST(Mvpctl, MissingHelperIsOneClearSentence) {
  mvpd_test::TempDir dir;
  const std::string lone = dir.file("mvpctl");
  fs::copy_file(kMvpctl, lone);
  auto r = mvpd_test::run({lone, "infer", "--help"});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("mvpctl-model"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  auto record = mvpd_test::run({lone, "record", "--help"});
  EXPECT_EQ(record.exit_code, 1);
  EXPECT_NE(record.err.find("mvpctl-capture"), std::string::npos) << record.err;
  auto own = mvpd_test::run({lone, "config", "--help"});
  EXPECT_EQ(own.exit_code, 0) << own.err;
}

// The light mvpctl loads none of the heavy libraries: catches a link line that pulls capture
// (OpenCV, Aravis), inference (LibTorch), libsystemd or Cyclone DDS (OpenSSL, iceoryx: ~10 ms)
// back in; the first three cost 0.6 s per start.
TEST(Mvpctl, LightBinaryLinksNoHeavyLibrary) {
  auto r = mvpd_test::run({"/usr/bin/ldd", kMvpctl});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* lib : {"libtorch", "libc10", "libopencv", "libaravis", "libsystemd", "libgdal",
                          "libddsc", "libiceoryx", "libssl"})
    EXPECT_EQ(r.out.find(lib), std::string::npos) << lib << " in:\n" << r.out;
}

// SIGINT reaches the helper through mvpctl (execv keeps the pid) and ends a recording cleanly:
// the summary is printed and the exit status is 0.
TEST(Mvpctl, SigintStopsRecordThroughMvpctl) {
  mvpd_test::TempDir dir;
  const std::string rig = dir.write("rig.yaml", R"(rig:
  name: unit
cameras:
  - name: a
    source: {type: synthetic, fps: 30, width: 64, height: 48}
    calibration:
      width: 64
      height: 48
      K: [[50, 0, 32], [0, 50, 24], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
      t: [0, 0, 3000]
)");
  mvpd_test::Child child(
      {kMvpctl, "record", "--config", rig, "--out", dir.file("rec"), "--duration", "120"},
      dir.file("record"));
  // Wait until frame sets are being written, so the signal lands in the recording loop.
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (
      std::chrono::steady_clock::now() < deadline &&
      !(fs::exists(dir.file("rec/index.jsonl")) && fs::file_size(dir.file("rec/index.jsonl")) > 0))
    std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(fs::exists(dir.file("rec/index.jsonl"))) << child.err();
  child.signal(SIGINT);
  auto code = child.wait_for(20s);
  ASSERT_TRUE(code.has_value()) << "record did not stop on SIGINT";
  EXPECT_EQ(*code, 0) << child.err();
  EXPECT_NE(child.out().find("interrupted"), std::string::npos) << child.out();
}

}  // namespace
