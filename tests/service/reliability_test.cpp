// Hostile and careless input, end to end through the real tools: every input an adversarial user or a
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

// Config check on a rig whose calibration is /dev/zero or /dev/urandom hung and grew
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

// /dev/zero given directly took 12-17 s to be refused by config check, calib import,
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

// Config check said OK for a checkpoint that is a directory or /dev/zero. Catches the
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

// A checkpoint with one flipped byte inside a tensor loaded silently (PyTorch's reader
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

// A recording with a camera data file deleted exited 1 (docs/recording.md promises 2
// for corruption). Catches the missing file being reported as an I/O failure again.
TEST_F(Reliability, RecordingWithDeletedDataFileIsExit2) {
  const std::string rec = record(dir_);
  ASSERT_TRUE(fs::exists(rec + "/a.png.bin"));
  fs::remove(rec + "/a.png.bin");
  expect_refused(mvpd_test::run_bounded({kMvpctl, "replay-info", rec}, dir_, "info"), 2,
                 "a.png.bin", "replay-info, deleted data file");
}

// Some mutated .png.bin files passed replay-info --verify. Every frame now carries a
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

// A second mvpd with the same rig in the same domain started silently and both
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

// ---- A hostile user's second round: names, counts, bombs, limits ---------------------------

namespace {

// `argv` run by sh under `limits` (ulimit arguments, e.g. "-n 11").
std::vector<std::string> under_ulimit(const std::string& limits,
                                      const std::vector<std::string>& argv) {
  std::string cmd = "ulimit " + limits + " && exec";
  for (const auto& a : argv) cmd += " '" + a + "'";
  return {"/bin/sh", "-c", cmd};
}

// The minimal rig with `name` as its rig name, HTTP off, on a domain no other test uses.
std::string named_rig(const mvpd_test::TempDir& dir, const std::string& name) {
  std::string rig = mvpd_test::kMinimalRig;
  rig.replace(rig.find("name: unit"), 10, "name: " + name);
  rig += "transport: {domain: 195}\nservice: {http: {listen: \"\"}}\n";
  return dir.write("named.yaml", rig);
}

}  // namespace

// A 70 KB rig name passed config check and crashed mvpd with SIGSEGV inside dds_create_writer
// (the name goes into the pose writer's USER_DATA). Catches the crash and config check and mvpd
// disagreeing: both refuse with exit 2, naming the limit.
TEST_F(Reliability, LongRigNameIsRefusedByMvpdAndConfigCheckAlike) {
  const std::string rig = named_rig(dir_, std::string(70000, 'r'));
  auto check = mvpd_test::run_bounded({kMvpctl, "config", "check", rig}, dir_, "check");
  expect_refused(check, 2, "named.yaml:", "config check, 70 KB rig name");
  EXPECT_NE(check.err.find("fit a DDS writer's user data"), std::string::npos) << check.err;
  auto daemon = mvpd_test::run_bounded({kMvpd, "--config", rig}, dir_, "mvpd", 60s);
  expect_refused(daemon, 2, "rig.name is 70000 bytes long", "mvpd, 70 KB rig name", kModelBound);
}

// 10,000 synthetic cameras without a model: config check said OK, mvpd grew 250 MB/s to
// 10.5 GB and ignored SIGTERM. Catches either tool accepting such a rig: refused at once.
TEST_F(Reliability, TenThousandCamerasAreRefusedAtOnce) {
  std::string rig = "rig: {name: many}\ncameras:\n";
  for (int i = 0; i < 10000; ++i) {
    rig += "  - {name: c" + std::to_string(i) +
           ", source: {type: synthetic, fps: 30}, calibration: {width: 640, height: 360, "
           "K: [[500, 0, 320], [0, 500, 180], [0, 0, 1]], dist: [0, 0, 0, 0, 0], "
           "R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]], t: [0, 0, 3000]}}\n";
  }
  const std::string path = dir_.write("many.yaml", rig);
  expect_refused(mvpd_test::run_bounded({kMvpctl, "config", "check", path}, dir_, "check"), 2,
                 "more than the 1024 a rig may have", "config check, 10000 cameras");
  expect_refused(mvpd_test::run_bounded({kMvpd, "--config", path}, dir_, "mvpd", 60s), 2,
                 "more than the 1024 a rig may have", "mvpd, 10000 cameras", kModelBound);
}

// SIGTERM during a long start-up (a rig of many cameras opening) waited for the start-up to end
// (over 30 s on the 10,000-camera rig). Catches the signal being left pending: the daemon
// exits 0 within a few seconds of it, before streaming, saying so.
TEST_F(Reliability, SigtermDuringStartupIsHonoured) {
  std::string rig = "rig: {name: slow-start}\ncameras:\n";
  for (int i = 0; i < 400; ++i) {
    rig += "  - {name: c" + std::to_string(i) +
           ", source: {type: synthetic, fps: 5}, calibration: {width: 64, height: 48, "
           "K: [[50, 0, 32], [0, 50, 24], [0, 0, 1]], dist: [0, 0, 0, 0, 0], "
           "R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]], t: [0, 0, 3000]}}\n";
  }
  rig += "transport: {domain: 196}\nservice: {http: {listen: \"\"}}\n";
  mvpd_test::Child daemon({kMvpd, "--config", dir_.write("slow.yaml", rig)}, dir_.file("slow"));
  // Wait for the start-up to be under way (the rig loaded, the cameras being built).
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (daemon.running() && std::chrono::steady_clock::now() < deadline &&
         daemon.err().find("http: off") == std::string::npos) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(daemon.running()) << daemon.err();
  const bool still_starting = daemon.err().find("mvpd started") == std::string::npos;
  const auto sent = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(20s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  ASSERT_TRUE(code.has_value()) << "SIGTERM ignored for 20 s:\n" << daemon.err().substr(0, 2000);
  EXPECT_EQ(*code, 0) << daemon.err().substr(0, 2000);
  EXPECT_LT(seconds, 5.0);
  std::printf("[ timing ] SIGTERM during start-up: exit %d after %.2f s (%s)\n", *code, seconds,
              still_starting ? "still starting" : "had started");
  if (still_starting)
    EXPECT_NE(daemon.err().find("SIGTERM during start-up"), std::string::npos) << daemon.err();
}

// A 46 MB checkpoint whose member data/0 inflated to 4 GiB passed config check, model verify
// and infer (25 s, 4.35 GB RSS). Catches a member being inflated before its size is compared
// with what its tensors need: here one storage record deflated with 256 MiB of zeros appended
// (declared in its header) is refused by the torch-free check and by LibTorch's loader alike,
// before inflating (well within the hang bound, however large the declared size).
TEST_F(Reliability, DeflateBombInACheckpointIsRefusedBeforeInflating) {
  const std::string good = models_->file("tiny.pth");
  const std::string bomb = dir_.file("bomb.pth");
  // Python's zipfile (stdlib) rewrites the archive: every member stored as torch.save writes
  // it, but the first storage record deflated with a long run of zeros after its bytes.
  const std::string script =
      "import sys, zipfile\n"
      "src, dst = sys.argv[1], sys.argv[2]\n"
      "with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, 'w') as zout:\n"
      "    done = False\n"
      "    for info in zin.infolist():\n"
      "        data = zin.read(info)\n"
      "        if not done and '/data/' in info.filename:\n"
      "            done = True\n"
      "            zout.writestr(info.filename, data + bytes(256 << 20), zipfile.ZIP_DEFLATED)\n"
      "        else:\n"
      "            zout.writestr(info.filename, data, zipfile.ZIP_STORED)\n";
  auto made = mvpd_test::run({"/usr/bin/python3", "-c", script, good, bomb});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  ASSERT_LT(fs::file_size(bomb), fs::file_size(good) + (4u << 20)) << "256 MiB deflate to ~256 KiB";
  const std::string rig = rig_with_model(dir_, kTinyModel, bomb, "bomb.yaml");
  auto check = mvpd_test::run_bounded({kMvpctl, "config", "check", rig}, dir_, "check");
  expect_refused(check, 2, "bomb.pth", "config check, deflate bomb");
  EXPECT_NE(check.err.find("refused before inflating"), std::string::npos) << check.err;
  auto verify = mvpd_test::run_bounded(
      {kMvpctl, "model", "verify", "--model-config", kTinyModel, "--checkpoint", bomb}, dir_,
      "verify", 60s);
  expect_refused(verify, 2, "refused before inflating", "model verify, deflate bomb", kModelBound);
  // The untouched file still verifies (the check refuses sizes, not deflate itself).
  auto ok = mvpd_test::run(
      {kMvpctl, "config", "check", rig_with_model(dir_, kTinyModel, good, "good.yaml")});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

// Under `ulimit -v 800000` mvpd --check spun at 100 % CPU with no output: OpenBLAS retries its
// start-up allocation forever, in a library constructor before main. Catches any hang there:
// the limit is refused before the libraries initialise, with one sentence and exit 1.
TEST_F(Reliability, AddressSpaceLimitTooLowIsRefusedBeforeOpenBlasSpins) {
  const std::string rig = named_rig(dir_, "small-vm");
  auto r = mvpd_test::run_bounded(under_ulimit("-v 800000", {kMvpd, "--config", rig, "--check"}),
                                  dir_, "vm", 30s);
  expect_refused(r, 1, "address-space limit (ulimit -v 800000 KiB) is too low", "mvpd, ulimit -v");
}

// Under `ulimit -v 1500000` the demo's CapturePipeline::start() threw std::system_error that
// nothing caught: "terminate called ...", rc 134. Catches the abort: exit 1 and a sentence
// naming the limits. 256 MiB thread stacks (ulimit -s) under a 1.3 GB address space leave room
// for the start-up but not for mvpd's own threads, whatever the machine. (A tighter -v makes
// other allocations fail first, some of them in libraries or threads that still abort: see
// docs/reliability.md.)
TEST_F(Reliability, ThreadCreationFailureIsASentenceNotAnAbort) {
  const std::string rig = named_rig(dir_, "no-threads");
  auto r = mvpd_test::run_bounded(
      under_ulimit("-v 1300000 && ulimit -s 262144", {kMvpd, "--config", rig}), dir_, "threads",
      60s);
  ASSERT_TRUE(r.exit_code.has_value()) << r.err;
  EXPECT_NE(*r.exit_code, 134) << "aborted:\n" << r.err;
  expect_refused(r, 1, "cannot create", "mvpd, no thread to be had", kModelBound);
  EXPECT_NE(r.err.find("ulimit -u, -v"), std::string::npos) << r.err;
}

// `mvpctl view` died with SIGSEGV (in Cyclone's dds_create_participant error path) under
// `ulimit -n 10` or 11. Catches the crash: exit 1 with a sentence naming the descriptors.
TEST_F(Reliability, ViewerOutOfFileDescriptorsSaysSoInsteadOfCrashing) {
  const std::string rig = named_rig(dir_, "few-fds");
  for (const char* n : {"10", "11", "12"}) {
    auto r = mvpd_test::run_bounded(
        under_ulimit(std::string("-n ") + n,
                     {kMvpctl, "view", "--config", rig, "--listen", "127.0.0.1:0"}),
        dir_, std::string("view") + n, 30s);
    // Whichever runs out first, the HTTP listener or DDS, says so in a sentence.
    ASSERT_TRUE(r.exit_code.has_value());
    EXPECT_EQ(*r.exit_code, 1) << n << ": " << r.err;
    EXPECT_TRUE(r.err.find("file descriptors") != std::string::npos ||
                r.err.find("Too many open files") != std::string::npos)
        << n << ": " << r.err;
  }
}

namespace {

std::uint32_t crc32_bytes(const std::string& s) {
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char c : s) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

std::string be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

std::string png_chunk(const std::string& type, const std::string& data) {
  return be32(static_cast<std::uint32_t>(data.size())) + type + data +
         be32(crc32_bytes(type + data));
}

// Replaces the last set's frame of camera 0 (the data file's last bytes: frames are contiguous)
// by `bytes`, index entry and CRC updated.
void replace_last_frame(const std::string& rec, const std::string& bytes) {
  const std::string data_file = rec + "/a.png.bin";
  std::istringstream lines(slurp(rec + "/index.jsonl"));
  std::vector<nlohmann::json> sets;
  for (std::string line; std::getline(lines, line);) sets.push_back(nlohmann::json::parse(line));
  auto& f = sets.back().at("frames").at(0);
  const std::size_t offset = f[3].get<std::size_t>();
  std::string data = slurp(data_file);
  data.resize(offset);
  spit(data_file, data + bytes);
  f[4] = bytes.size();
  f[5] = crc32_bytes(bytes);
  std::string out;
  for (const auto& j : sets) out += j.dump() + "\n";
  spit(rec + "/index.jsonl", out);
}

}  // namespace

// A 1.1 MB frame with valid CRCs declaring 20000x20000 pixels: replay-info --verify took 10 s
// and 1.24 GB before "corrupt PNG image". Catches decoding before the header's size is
// compared with the camera's: refused naming both sizes, at once.
TEST_F(Reliability, PngBombInARecordingIsRefusedFromItsHeader) {
  const std::string rec = record(dir_);
  std::string ihdr = be32(20000) + be32(20000);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);  // 8-bit grey, deflate, no filter, no interlace
  std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + png_chunk("IHDR", ihdr) +
                    png_chunk("IDAT", std::string(1 << 16, '\0')) + png_chunk("IEND", "");
  replace_last_frame(rec, png);
  auto r = mvpd_test::run_bounded({kMvpctl, "replay-info", rec, "--verify"}, dir_, "verify");
  expect_refused(r, 2, "declares 20000x20000 pixels, the camera is 640x360",
                 "replay-info --verify, PNG bomb");
  EXPECT_NE(r.err.find("frame 3"), std::string::npos) << r.err;
}

// Unclear answers about damaged recordings. Catches: nlohmann's raw
// "[json.exception.type_error.304]" for a deeply nested index line; `--verify` of a recording
// with no readable set claiming to be an old recording without checksums (it verified nothing);
// duplicate camera names in recording.json passing replay-info.
TEST_F(Reliability, DamagedRecordingsGetSentencesNotLibraryText) {
  const std::string rec = record(dir_);
  const std::string nested = dir_.file("nested");
  fs::copy(rec, nested, fs::copy_options::recursive);
  spit(nested + "/index.jsonl",
       std::string(10000, '[') + std::string(10000, ']') + "\n" + slurp(rec + "/index.jsonl"));
  auto n = mvpd_test::run_bounded({kMvpctl, "replay-info", nested}, dir_, "nested");
  expect_refused(n, 2, "index.jsonl:1: index line is array, not an object", "nested index line");
  EXPECT_EQ(n.err.find("json.exception"), std::string::npos) << n.err;

  const std::string empty = dir_.file("empty");
  fs::copy(rec, empty, fs::copy_options::recursive);
  spit(empty + "/index.jsonl", "{\"set\": 0, \"src\"");  // cut inside its first line
  auto e = mvpd_test::run_bounded({kMvpctl, "replay-info", empty, "--verify"}, dir_, "empty");
  expect_refused(e, 2, "no readable frame set to verify", "--verify, no readable set");
  EXPECT_EQ(e.out.find("no per-frame checksums"), std::string::npos) << e.out;

  const std::string twins = dir_.file("twins");
  fs::copy(rec, twins, fs::copy_options::recursive);
  auto manifest = nlohmann::json::parse(slurp(twins + "/recording.json"));
  auto second = manifest.at("cameras").at(0);
  second["file"] = "b.png.bin";
  manifest.at("cameras").push_back(second);
  spit(twins + "/recording.json", manifest.dump());
  auto t = mvpd_test::run_bounded({kMvpctl, "replay-info", twins}, dir_, "twins");
  expect_refused(t, 2, "name 'a' is camera 0's already", "duplicate camera names");
}

// `mvpctl pub --rate 1e-300` published unpaced (1e9 / 1e-300 ns overflowed into a negative
// period). Catches a rate whose period cannot be waited being accepted.
TEST_F(Reliability, PubRateTooSmallToPaceIsRefused) {
  auto r = mvpd_test::run_bounded(
      {kMvpctl, "pub", "--synthetic", "--rate", "1e-300", "--domain", "197"}, dir_, "pub");
  expect_refused(r, 2, "--rate must be 0 (as fast as possible) or 0.001..100000 Hz",
                 "pub --rate 1e-300");
}

// Corrupt frames in a replayed recording were counted in mvpd_camera_decode_errors_total but
// never logged, and health stayed "running". Catches both: a warning line naming the camera
// and the problem (not one per frame), and the daemon's state degraded.
TEST_F(Reliability, CorruptFramesDuringReplayAreWarnedAboutAndDegradeHealth) {
  const std::string rec = record(dir_);
  std::string data = slurp(rec + "/a.png.bin");
  const std::size_t second = data.find("\x89PNG", 8);
  ASSERT_NE(second, std::string::npos);
  data[second + 200] ^= 0x01;  // frame 1 fails its CRC-32 on every loop
  spit(rec + "/a.png.bin", data);
  std::string rig = mvpd_test::kMinimalRig;
  rig.replace(rig.find("{type: synthetic, fps: 30}"), 26,
              "{type: replay, path: " + rec + ", loop: true}");
  rig += "transport: {domain: 198}\nservice: {metrics_interval_s: 1, http: {listen: \"\"}}\n";
  mvpd_test::Child daemon({kMvpd, "--config", dir_.write("replay.yaml", rig)}, dir_.file("replay"));
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  auto seen = [&](const std::string& needle) {
    return daemon.err().find(needle) != std::string::npos;
  };
  while (daemon.running() && std::chrono::steady_clock::now() < deadline &&
         !(seen("camera 'a': bad frame") && seen("degraded"))) {
    std::this_thread::sleep_for(100ms);
  }
  std::this_thread::sleep_for(2s);  // a few more loops: more bad frames, no more warnings
  daemon.signal(SIGTERM);
  ASSERT_TRUE(daemon.wait_for(20s).has_value());
  const std::string log = daemon.err();
  EXPECT_NE(log.find("camera 'a': bad frame:"), std::string::npos) << log;
  EXPECT_NE(log.find("checksum mismatch"), std::string::npos) << log;
  EXPECT_NE(log.find("a delivers bad frames"), std::string::npos) << log;
  std::size_t warnings = 0;
  for (std::size_t at = log.find("bad frame:"); at != std::string::npos;
       at = log.find("bad frame:", at + 1))
    ++warnings;
  EXPECT_LE(warnings, 2u) << "one warning per 10 s, not one per bad frame:\n" << log;
}
