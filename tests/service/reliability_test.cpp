// Issue 15's cases, end to end through the real tools: every input an adversarial user or a
// damaged disk gives (devices, FIFOs, directories, flipped bytes, deleted files) ends with exit 2
// and a sentence naming the file, promptly; a second mvpd for one rig exits 1 naming the first.
// Runs inside scripts/test.sh's private network namespace (record and the daemons use DDS).
//
// Each case measures its wall time with a generous bound (kHangBound): it is a hang check on a
// busy 2-core machine, not a benchmark; the times are printed for the record.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "mvpd_test/bounded_run.hpp"
#include "mvpd_test/child.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/rigs.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kMvpctl = MVPCTL_PATH;
const std::string kMvpd = MVPD_PATH;
constexpr double kHangBound = 10.0;  // seconds; the requirement is 2 s on a quiet machine
// Cases that start LibTorch (mvpctl-model, mvpd with a model): 0.6 s quiet, 5-7 s seen with the
// 2 cores shared by several builds.
constexpr double kModelBound = 30.0;

const fs::path kSource = MVPD_SOURCE_DIR;
const std::string kTinyModel = (kSource / "tests/service/data/tiny-3view.yaml").string();

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// Expects exit `code` well within the hang bound and `needle` (a path, a pid) in stderr.
void expect_refused(const mvpd_test::BoundedRun& r, int code, const std::string& needle,
                    const std::string& what, double bound = kHangBound) {
  ASSERT_TRUE(r.exit_code.has_value()) << what << ": still running after " << r.seconds << " s";
  EXPECT_EQ(*r.exit_code, code) << what << "\nstdout: " << r.out << "\nstderr: " << r.err;
  EXPECT_LT(r.seconds, bound) << what;
  EXPECT_NE(r.err.find(needle), std::string::npos)
      << what << ": stderr does not name '" << needle << "':\n"
      << r.err;
  std::printf("[ timing ] %s: exit %d after %.2f s\n", what.c_str(), r.exit_code.value_or(-1),
              r.seconds);
}

// A rig with one synthetic camera whose calibration is read from `calibration`.
std::string rig_with_calibration(const mvpd_test::TempDir& dir, const std::string& calibration,
                                 const std::string& name) {
  return dir.write(name,
                   "rig: {name: hygiene}\ncameras:\n"
                   "  - name: a\n    source: {type: synthetic, fps: 30}\n"
                   "    calibration: {file: " +
                       calibration + ", format: panoptic}\n");
}

// Three synthetic cameras (those of config/examples/synthetic-5cam.yaml, as the tiny 3-view
// model needs) and an inference section naming `model_config` and `checkpoint`.
std::string rig_with_model(const mvpd_test::TempDir& dir, const std::string& model_config,
                           const std::string& checkpoint, const std::string& name) {
  const std::string calib = (kSource / "config/examples/synthetic-5cam.yaml").string();
  std::string rig = "rig: {name: model}\ncameras:\n";
  for (int i = 0; i < 3; ++i) {
    rig += "  - {name: cam" + std::to_string(i) +
           ", source: {type: synthetic, fps: 10}, calibration: {file: " + calib + "}}\n";
  }
  rig += "inference:\n  model_config: " + model_config + "\n  checkpoint: " + checkpoint +
         "\n  threads: 1\n";
  return dir.write(name, rig);
}

// Flips one byte in the middle of the first tensor record (a zip member under data/) of a
// torch.save archive, leaving every zip header intact, as a bad disk sector or a bit flip in
// transfer would. Sizes come from the central directory (the writer uses data descriptors, so
// local headers carry none). Returns the member's name.
std::string flip_byte_in_tensor(const std::string& path) {
  std::string bytes = slurp(path);
  auto u16 = [&](std::size_t at) {
    return static_cast<std::size_t>(static_cast<unsigned char>(bytes[at])) |
           static_cast<std::size_t>(static_cast<unsigned char>(bytes[at + 1])) << 8;
  };
  auto u32 = [&](std::size_t at) { return u16(at) | u16(at + 2) << 16; };
  for (std::size_t at = bytes.find("PK\x01\x02"); at != std::string::npos;
       at = bytes.find("PK\x01\x02", at + 4)) {
    const std::size_t size = u32(at + 20), name_len = u16(at + 28), local = u32(at + 42);
    const std::string name = bytes.substr(at + 46, name_len);
    if (name.find("/data/") == std::string::npos || size < 64) continue;
    const std::size_t data = local + 30 + u16(local + 26) + u16(local + 28);
    bytes[data + size / 2] ^= 0x10;
    spit(path, bytes);
    return name;
  }
  return "";
}

class Reliability : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    models_ = new mvpd_test::TempDir();
    auto r = mvpd_test::run({kMvpctl, "model", "init", "--model-config", kTinyModel, "--seed", "3",
                             "-o", models_->file("tiny.pth")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete models_;
    models_ = nullptr;
  }
  static mvpd_test::TempDir* models_;
  mvpd_test::TempDir dir_;
};
mvpd_test::TempDir* Reliability::models_ = nullptr;

// Issue 15: config check on a rig whose calibration is /dev/zero or /dev/urandom hung and grew
// to 2.4 GB; a FIFO without a writer hung forever. Now: exit 2 at once, naming the file.
TEST_F(Reliability, ConfigCheckRefusesDeviceAndFifoCalibrations) {
  const std::string fifo = dir_.file("calibration.json");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& calib : {std::string("/dev/zero"), std::string("/dev/urandom"), fifo}) {
    const std::string rig = rig_with_calibration(dir_, calib, "rig.yaml");
    auto r = mvpd_test::run_bounded({kMvpctl, "config", "check", rig}, dir_, "check");
    expect_refused(r, 2, calib, "config check, calibration " + calib);
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
  }
}

// Issue 15: /dev/zero given directly took 12-17 s to be refused by config check, calib import,
// eval and a rig's model_config. Catches any of those reading a device again.
TEST_F(Reliability, DevZeroAsDirectInputIsRefusedAtOnce) {
  expect_refused(mvpd_test::run_bounded({kMvpctl, "config", "check", "/dev/zero"}, dir_, "a"), 2,
                 "/dev/zero", "config check /dev/zero");
  expect_refused(mvpd_test::run_bounded({kMvpctl, "calib", "import", "--panoptic", "/dev/zero",
                                         "--cameras", "00_03", "-o", dir_.file("out.yaml")},
                                        dir_, "b"),
                 2, "/dev/zero", "calib import --panoptic /dev/zero");
  expect_refused(mvpd_test::run_bounded({kMvpctl, "eval", "/dev/zero"}, dir_, "c"), 2, "/dev/zero",
                 "eval /dev/zero");
  const std::string rig = rig_with_model(dir_, "/dev/zero", models_->file("tiny.pth"), "m.yaml");
  expect_refused(mvpd_test::run_bounded({kMvpctl, "config", "check", rig}, dir_, "d"), 2,
                 "/dev/zero", "config check, model_config /dev/zero");
  EXPECT_FALSE(fs::exists(dir_.file("out.yaml")));
}

// Issue 15: config check said OK for a checkpoint that is a directory or /dev/zero. Catches the
// checkpoint being checked for existence only.
TEST_F(Reliability, ConfigCheckRefusesCheckpointThatIsNotAFile) {
  fs::create_directories(dir_.file("ckpt.pth"));
  for (const std::string& ckpt : {dir_.file("ckpt.pth"), std::string("/dev/zero")}) {
    const std::string rig = rig_with_model(dir_, kTinyModel, ckpt, "rig.yaml");
    auto r = mvpd_test::run_bounded({kMvpctl, "config", "check", rig}, dir_, "check");
    expect_refused(r, 2, ckpt, "config check, checkpoint " + ckpt);
    EXPECT_EQ(r.out.find("OK"), std::string::npos) << r.out;
  }
}

// Issue 15: a checkpoint with one flipped byte inside a tensor loaded silently (PyTorch's reader
// skips CRC checks). config check (through mvpctl-model model verify) and mvpd --check now name
// the member and the file and exit 2; the intact checkpoint still passes both.
TEST_F(Reliability, FlippedByteInATensorIsFoundByConfigCheckAndMvpdCheck) {
  const std::string good = models_->file("tiny.pth");
  const std::string good_rig = rig_with_model(dir_, kTinyModel, good, "good.yaml");
  auto ok = mvpd_test::run_bounded({kMvpctl, "config", "check", good_rig}, dir_, "good", 60s);
  ASSERT_TRUE(ok.exit_code.has_value());
  EXPECT_EQ(*ok.exit_code, 0) << ok.err;
  std::printf("[ timing ] config check with checkpoint verification: %.2f s\n", ok.seconds);

  const std::string bad = dir_.file("flipped.pth");
  fs::copy_file(good, bad);
  const std::string member = flip_byte_in_tensor(bad);
  ASSERT_FALSE(member.empty()) << "no tensor record found in " << bad;
  const std::string bad_rig = rig_with_model(dir_, kTinyModel, bad, "bad.yaml");
  auto check = mvpd_test::run_bounded({kMvpctl, "config", "check", bad_rig}, dir_, "bad", 60s);
  expect_refused(check, 2, bad, "config check, flipped checkpoint byte", kModelBound);
  EXPECT_NE(check.err.find(member), std::string::npos) << check.err;
  EXPECT_NE(check.err.find("CRC-32"), std::string::npos) << check.err;

  auto daemon_check =
      mvpd_test::run_bounded({kMvpd, "--config", bad_rig, "--check"}, dir_, "mvpd", 60s);
  ASSERT_TRUE(daemon_check.exit_code.has_value());
  EXPECT_EQ(*daemon_check.exit_code, 2) << daemon_check.out << daemon_check.err;
  EXPECT_NE((daemon_check.out + daemon_check.err).find(member), std::string::npos)
      << daemon_check.out << daemon_check.err;
}

// A short PNG recording of the minimal rig made by the real recorder.
std::string record(const mvpd_test::TempDir& dir) {
  const std::string rig = dir.write("rec-rig.yaml", mvpd_test::kMinimalRig);
  const std::string out = dir.file("rec");
  auto r = mvpd_test::run({kMvpctl, "record", "--config", rig, "--out", out, "--frames", "4"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return out;
}

// Issue 15: a recording with a camera data file deleted exited 1 (docs/recording.md promises 2
// for corruption). Catches the missing file being reported as an I/O failure again.
TEST_F(Reliability, RecordingWithDeletedDataFileIsExit2) {
  const std::string rec = record(dir_);
  ASSERT_TRUE(fs::exists(rec + "/a.png.bin"));
  fs::remove(rec + "/a.png.bin");
  expect_refused(mvpd_test::run_bounded({kMvpctl, "replay-info", rec}, dir_, "info"), 2,
                 "a.png.bin", "replay-info, deleted data file");
}

// Issue 15: some mutated .png.bin files passed replay-info --verify. Every frame now carries a
// CRC-32 in the index: one flipped byte anywhere in a frame is found and named. A recording
// without checksums (made before) still verifies by decoding, and says it cannot check bytes.
TEST_F(Reliability, MutatedFrameFailsVerifyAndOldRecordingsStillRead) {
  const std::string rec = record(dir_);
  auto clean = mvpd_test::run({kMvpctl, "replay-info", rec, "--verify"});
  ASSERT_EQ(clean.exit_code, 0) << clean.err;
  EXPECT_NE(clean.out.find("matches its CRC-32"), std::string::npos) << clean.out;

  // A recording as made before checksums: 5-element frame entries.
  const std::string old_rec = dir_.file("old");
  fs::copy(rec, old_rec, fs::copy_options::recursive);
  std::istringstream lines(slurp(old_rec + "/index.jsonl"));
  std::string stripped;
  for (std::string line; std::getline(lines, line);) {
    auto j = nlohmann::json::parse(line);
    for (auto& frame : j.at("frames")) frame.erase(5);  // [seq,dev,host,offset,size,crc]
    stripped += j.dump() + "\n";
  }
  spit(old_rec + "/index.jsonl", stripped);
  auto old = mvpd_test::run({kMvpctl, "replay-info", old_rec, "--verify"});
  EXPECT_EQ(old.exit_code, 0) << old.err << "\n" << stripped;
  EXPECT_NE(old.out.find("no per-frame checksums"), std::string::npos) << old.out;

  // One byte of the second frame's PNG data, past the signature and header chunk.
  std::string data = slurp(rec + "/a.png.bin");
  const std::size_t second = data.find("\x89PNG", 8);
  ASSERT_NE(second, std::string::npos);
  data[second + 200] ^= 0x01;
  spit(rec + "/a.png.bin", data);
  auto bad = mvpd_test::run_bounded({kMvpctl, "replay-info", rec, "--verify"}, dir_, "verify");
  expect_refused(bad, 2, "a.png.bin", "replay-info --verify, mutated frame");
  EXPECT_NE(bad.err.find("checksum mismatch"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("frame 1"), std::string::npos) << bad.err;
}

// A daemon rig without a model (one synthetic camera) on a domain no other test uses.
std::string daemon_rig(const mvpd_test::TempDir& dir, const std::string& name, bool redundant) {
  std::string rig = mvpd_test::kMinimalRig;
  rig += "transport: {domain: 187";
  if (redundant) rig += ", allow_redundant_publishers: true";
  // Redundant publishers on one host need an HTTP port each (any free one); the duplicate case
  // keeps the default port, as the same YAML started twice would.
  rig += redundant ? "}\nservice: {metrics_interval_s: 1, http: {listen: \"127.0.0.1:0\"}}\n"
                   : "}\nservice: {metrics_interval_s: 1}\n";
  return dir.write(name, rig);
}

// Waits (bounded) until the daemon logged that it started.
bool wait_started(mvpd_test::Child& daemon, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline && daemon.running()) {
    if ((daemon.err() + daemon.out()).find("mvpd started") != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

// Issue 15: a second mvpd with the same rig in the same domain started silently and both
// published on one topic (interleaved sequence numbers). Now the newcomer exits 1 within the
// bound naming the first instance's pid; the first keeps running.
TEST_F(Reliability, SecondDaemonForOneRigExitsNamingTheFirst) {
  const std::string rig = daemon_rig(dir_, "rig.yaml", false);
  mvpd_test::Child first({kMvpd, "--config", rig}, dir_.file("first"));
  ASSERT_TRUE(wait_started(first, 30s)) << first.err();
  auto second = mvpd_test::run_bounded({kMvpd, "--config", rig}, dir_, "second");
  expect_refused(second, 1, "pid " + std::to_string(first.pid()), "second mvpd, same rig",
                 kModelBound);
  EXPECT_NE(second.err.find("allow_redundant_publishers"), std::string::npos) << second.err;
  EXPECT_TRUE(first.running()) << first.err();
  first.signal(SIGTERM);
  auto code = first.wait_for(10s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << first.err();
}

// transport.allow_redundant_publishers: true keeps both daemons running (hot standby), the
// second saying so. Catches the option being ignored.
TEST_F(Reliability, RedundantPublishersAllowedByTheRig) {
  const std::string rig = daemon_rig(dir_, "rig.yaml", true);
  mvpd_test::Child first({kMvpd, "--config", rig}, dir_.file("first"));
  ASSERT_TRUE(wait_started(first, 30s)) << first.err();
  mvpd_test::Child second({kMvpd, "--config", rig}, dir_.file("second"));
  ASSERT_TRUE(wait_started(second, 30s)) << second.err();
  EXPECT_FALSE(second.wait_for(3s).has_value()) << "second exited: " << second.err();
  EXPECT_NE((second.err() + second.out()).find("redundant publisher"), std::string::npos)
      << second.err();
  first.signal(SIGTERM);
  second.signal(SIGTERM);
  EXPECT_TRUE(first.wait_for(10s).has_value());
  EXPECT_TRUE(second.wait_for(10s).has_value());
}

// A subscriber (mvpctl echo) warns once when two matched writers announce one rig, naming both
// processes. Two `mvpctl pub` stand in for two daemons (they announce themselves the same way).
// Catches the subscriber side of the detection.
TEST_F(Reliability, SubscriberWarnsAboutTwoWritersOfOneRig) {
  auto pub = [&](const std::string& tag) {
    return std::make_unique<mvpd_test::Child>(
        std::vector<std::string>{kMvpctl, "pub", "--synthetic", "--domain", "188", "--rig", "twin",
                                 "--rate", "50"},
        dir_.file(tag));
  };
  auto a = pub("pub-a");
  auto b = pub("pub-b");
  auto echo = mvpd_test::run_bounded(
      {kMvpctl, "echo", "--domain", "188", "--count", "100", "--timeout", "20"}, dir_, "echo", 60s);
  ASSERT_TRUE(echo.exit_code.has_value());
  EXPECT_EQ(*echo.exit_code, 0) << echo.err;
  EXPECT_NE(echo.err.find("two publishers of rig 'twin'"), std::string::npos) << echo.err;
  EXPECT_NE(echo.err.find("pid " + std::to_string(a->pid())), std::string::npos) << echo.err;
  EXPECT_NE(echo.err.find("pid " + std::to_string(b->pid())), std::string::npos) << echo.err;
  // Once, not per frame.
  const std::size_t first = echo.err.find("two publishers");
  EXPECT_EQ(echo.err.find("two publishers", first + 1), std::string::npos) << echo.err;
}

}  // namespace
