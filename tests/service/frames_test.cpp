// A rig split across processes: capture-role mvpd nodes publish their cameras' frames
// on DDS, an inference-role mvpd receives them as `source: dds` cameras. Real processes, real
// Cyclone DDS inside scripts/test.sh's private network namespace (loopback), the tiny model on
// the CPU. The synthetic cameras of every daemon run on the real-time grid, so two daemons
// running at the same time show the same scene frame at the same instant: a split run and a
// single-process run of the same rig, side by side on two DDS domains, see the same frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "mvpd_test/child.hpp"
#include "mvpd_test/process.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

const std::string kMvpd = MVPD_PATH;
const std::string kMvpctl = MVPCTL_PATH;

class FramesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    checkpoint_dir_ = new mvpd_test::TempDir();
    auto r = mvpd_test::run({kMvpctl, "model", "init", "--model-config", model(), "--seed", "3",
                             "-o", checkpoint_dir_->file("tiny.pth")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete checkpoint_dir_;
    checkpoint_dir_ = nullptr;
  }
  static std::string model() {
    return (fs::path(MVPD_SOURCE_DIR) / "tests/service/data/tiny-3view.yaml").string();
  }
  static std::string calibration() {
    return (fs::path(MVPD_SOURCE_DIR) / "config/examples/synthetic-5cam.yaml").string();
  }
  static std::string synthetic_camera(int i) {
    return "  - {name: cam" + std::to_string(i) +
           ", source: {type: synthetic, persons: 2, seed: 5, fps: 10}, calibration: {file: " +
           calibration() + ", camera: cam" + std::to_string(i) + "}}\n";
  }
  static std::string dds_camera(int i, const std::string& rig) {
    return "  - {name: cam" + std::to_string(i) + ", source: {type: dds, rig: " + rig +
           ", camera: cam" + std::to_string(i) +
           ", fps: 10}, calibration: {file: " + calibration() + ", camera: cam" +
           std::to_string(i) + "}}\n";
  }
  // Sync tolerance 30 ms rather than the demo's 5: the inference node's one local camera and its
  // remote ones are matched by timestamp, and a one-way clock offset estimate cannot tell the
  // frames' transfer delay from clock offset (docs/multihost.md#clocks), so remote frames arrive
  // placed that much late: 2-3 ms for a 900 KiB raw frame in the release build, 16-20 ms in the
  // ASan build. 30 ms still pairs only the frames of one instant (the cameras are 100 ms apart).
  static std::string inference_sections(int domain) {
    return "sync: {ring_size: 2, ring_policy: latest, tolerance_ms: 30}\ninference:\n"
           "  model_config: " +
           model() + "\n  checkpoint: " + checkpoint_dir_->file("tiny.pth") +
           "\n  score_threshold: 0.0\n  threads: 1\ntracking: {enabled: false}\n" +
           "transport: {domain: " + std::to_string(domain) +
           ", qos: {reliability: reliable, history_depth: 16}}\n";
  }
  // The single-process rig: cam0..cam2 local.
  std::string single_rig(int domain) {
    std::string y = "rig: {name: e2e}\ncameras:\n";
    for (int i = 0; i < 3; ++i) y += synthetic_camera(i);
    y += inference_sections(domain) + "service: {metrics_interval_s: 1, http: {listen: ''}}\n";
    return dir_.write("single.yaml", y);
  }
  // The capture node "cap": cam0 and cam1 (and `extra`, cameras the inference rig does not list).
  std::string capture_rig(int domain, const std::string& encoding, const std::string& extra = "") {
    std::string y = "rig: {name: cap}\ncameras:\n" + synthetic_camera(0) + synthetic_camera(1) +
                    extra + "transport: {domain: " + std::to_string(domain) +
                    "}\nservice: {role: capture, frames: {encoding: " + encoding +
                    "}, metrics_interval_s: 1, http: {listen: ''}}\n";
    return dir_.write("capture-" + encoding + ".yaml", y);
  }
  // The inference node "e2e": cam0 and cam1 from "cap", cam2 local.
  std::string inference_rig(int domain) {
    std::string y = "rig: {name: e2e}\ncameras:\n" + dds_camera(0, "cap") + dds_camera(1, "cap") +
                    synthetic_camera(2) + inference_sections(domain) +
                    "service: {role: inference, metrics_interval_s: 1, http: {listen: ''}}\n";
    return dir_.write("inference.yaml", y);
  }

  // Pose frames as `mvpctl echo --json` prints them.
  static std::vector<json> echo(int domain, int count) {
    auto r = mvpd_test::run({kMvpctl, "echo", "--json", "--count", std::to_string(count),
                             "--timeout", "120", "--domain", std::to_string(domain),
                             "--reliability", "reliable", "--history", "16"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::vector<json> out;
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line))
      if (!line.empty()) out.push_back(json::parse(line));
    return out;
  }
  // The newest status of `rig` among a few (the capture node publishes its own on the same topic).
  static std::optional<json> status_of(int domain, const std::string& rig) {
    auto r = mvpd_test::run({kMvpctl, "echo", "--status", "--json", "--count", "4", "--timeout",
                             "20", "--domain", std::to_string(domain)});
    std::optional<json> found;
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.empty()) continue;
      json s = json::parse(line);
      if (s["rig"] == rig) found = s;
    }
    return found;
  }
  static const json* camera(const json& status, const std::string& name) {
    for (const auto& c : status["cameras"])
      if (c["name"] == name) return &c;
    return nullptr;
  }
  // Waits until `pred` holds for the inference rig's status (or the limit passes).
  template <typename Pred>
  static std::optional<json> wait_status(int domain, Pred pred, std::chrono::seconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    std::optional<json> last;
    while (std::chrono::steady_clock::now() < deadline) {
      last = status_of(domain, "e2e");
      if (last && pred(*last)) return last;
    }
    return std::nullopt;
  }

  static void stop(mvpd_test::Child& daemon) {
    daemon.signal(SIGTERM);
    auto code = daemon.wait_for(10s);
    ASSERT_TRUE(code.has_value()) << "mvpd did not stop";
    EXPECT_EQ(*code, 0) << daemon.err();
  }

  // Runs the single-process rig and the split rig at the same time and returns pairs of pose
  // frames of the same scene instant (same stamp within a quarter period; the split's stamps
  // carry the clock offset estimate, a fraction of a millisecond on one host).
  std::vector<std::pair<json, json>> side_by_side(const std::string& encoding, int base_domain) {
    const int single_domain = base_domain, split_domain = base_domain + 1;
    mvpd_test::Child single({kMvpd, "--config", single_rig(single_domain)}, dir_.file("single"));
    mvpd_test::Child inference({kMvpd, "--config", inference_rig(split_domain)},
                               dir_.file("inference"));
    mvpd_test::Child capture({kMvpd, "--config", capture_rig(split_domain, encoding)},
                             dir_.file("capture"));
    std::vector<json> a, b;
    // 40 frames each (about 5 s): the single process starts streaming a second or two before the
    // three-process split, and with 12 frames the two windows sometimes did not overlap at all.
    std::thread t([&] { a = echo(single_domain, 40); });
    b = echo(split_domain, 40);
    t.join();
    EXPECT_TRUE(single.running()) << single.err();
    EXPECT_TRUE(inference.running()) << inference.err();
    EXPECT_TRUE(capture.running()) << capture.err();
    std::vector<std::pair<json, json>> pairs;
    for (const auto& fb : b) {
      for (const auto& fa : a) {
        const double d = std::abs(static_cast<double>(fa["stamp_ns"].get<std::int64_t>() -
                                                      fb["stamp_ns"].get<std::int64_t>()));
        if (d < 25e6) pairs.emplace_back(fa, fb);
      }
    }
    stop(capture);
    stop(inference);
    stop(single);
    if (pairs.empty()) {
      ADD_FAILURE() << "no frame of the same instant in both runs\nsingle:\n"
                    << single.err() << "\ninference:\n"
                    << inference.err() << "\ncapture:\n"
                    << capture.err();
    }
    return pairs;
  }

  static mvpd_test::TempDir* checkpoint_dir_;
  mvpd_test::TempDir dir_;
};
mvpd_test::TempDir* FramesTest::checkpoint_dir_ = nullptr;

// Raw frames are the capture node's pixels unchanged: the split rig's poses equal the single
// process's for the same scene frames, to float rounding. Bit-identical is not what two
// processes give every run: LibTorch's CPU arithmetic differed in the last digits on some runs
// (a joint 0.6 um apart, a confidence of 2e-7 by 6e-6 of itself; the release CI dry run and
// TSan, 2026-12-22), so joints must agree within 0.01 mm and confidences and scores within 1e-4
// of themselves. Any change of the pixels on the way (row stride, colour order, a lossy step:
// JPEG moves joints by millimetres, below), frames of different instants combined into one set
// (clock offset applied with the wrong sign, trigger/timestamp mix-ups) or cameras swapped moves
// them by far more.
TEST_F(FramesTest, SplitRigWithRawFramesGivesTheSamePoses) {
  const auto pairs = side_by_side("raw", 171);
  auto close = [](double a, double b) {
    return std::abs(a - b) <= 1e-4 * std::max(std::abs(a), std::abs(b)) + 1e-12;
  };
  double worst_mm = 0;
  for (const auto& [single, split] : pairs) {
    ASSERT_EQ(single["persons"].size(), 5u);
    ASSERT_EQ(split["persons"].size(), 5u)
        << "stamps " << single["stamp_ns"] << " / " << split["stamp_ns"];
    for (std::size_t p = 0; p < 5; ++p) {
      const auto& a = single["persons"][p];
      const auto& b = split["persons"][p];
      EXPECT_TRUE(close(a["score"].get<double>(), b["score"].get<double>()))
          << a["score"] << " / " << b["score"];
      ASSERT_EQ(a["joints"].size(), b["joints"].size());
      for (std::size_t j = 0; j < a["joints"].size(); ++j) {
        const auto& ja = a["joints"][j];
        const auto& jb = b["joints"][j];
        for (const char* axis : {"x", "y", "z"}) {
          const double d_mm = std::abs(ja[axis].get<double>() - jb[axis].get<double>()) * 1000.0;
          worst_mm = std::max(worst_mm, d_mm);
          EXPECT_LE(d_mm, 0.01) << "person " << p << " joint " << j << " " << axis << ", stamps "
                                << single["stamp_ns"] << " / " << split["stamp_ns"];
        }
        EXPECT_TRUE(close(ja["confidence"].get<double>(), jb["confidence"].get<double>()))
            << "person " << p << " joint " << j << ": " << ja["confidence"] << " / "
            << jb["confidence"];
      }
    }
  }
  std::cout << "raw: worst joint coordinate difference " << worst_mm << " mm over " << pairs.size()
            << " frame pairs\n";
}

// JPEG (quality 90, 4:2:0) changes pixels slightly: each person's joints stay within 30 mm of
// the single process's on average (the tiny random model, threshold 0: every query kept), and
// the scores within 0.05. Catches a broken decode (garbage images move the joints by metres),
// colour channels swapped, or the wrong frame decoded into a camera.
TEST_F(FramesTest, SplitRigWithJpegFramesStaysClose) {
  const auto pairs = side_by_side("jpeg", 173);
  double worst = 0;
  for (const auto& [single, split] : pairs) {
    ASSERT_EQ(single["persons"].size(), split["persons"].size());
    for (std::size_t p = 0; p < single["persons"].size(); ++p) {
      const auto& ja = single["persons"][p]["joints"];
      const auto& jb = split["persons"][p]["joints"];
      ASSERT_EQ(ja.size(), jb.size());
      double sum = 0;
      for (std::size_t j = 0; j < ja.size(); ++j) {
        const double dx = ja[j]["x"].get<double>() - jb[j]["x"].get<double>();
        const double dy = ja[j]["y"].get<double>() - jb[j]["y"].get<double>();
        const double dz = ja[j]["z"].get<double>() - jb[j]["z"].get<double>();
        sum += std::sqrt(dx * dx + dy * dy + dz * dz) * 1000.0;
      }
      const double mean_mm = sum / static_cast<double>(ja.size());
      worst = std::max(worst, mean_mm);
      EXPECT_LT(mean_mm, 30.0) << "person " << p;
      EXPECT_NEAR(single["persons"][p]["score"].get<double>(),
                  split["persons"][p]["score"].get<double>(), 0.05);
    }
  }
  std::cout << "jpeg: worst mean joint difference " << worst << " mm over " << pairs.size()
            << " frame pairs\n";
}

// Faults: the capture node killed makes its cameras lost and the inference rig degraded while
// the inference node keeps running (its local camera streams on); frames of a camera the
// inference rig does not list are ignored; a capture node started again (here with a test-only
// clock offset of +3 s) is picked up without restarting the inference node, its offset
// estimated (about -3000 ms) and compensated (frame sets with the local camera form again, so
// poses flow). Catches a lost node that hangs or kills the inference node, a camera that never
// recovers, an offset estimate with the wrong sign or not applied to matching.
TEST_F(FramesTest, CaptureNodeLossDegradesRecoversAndClockOffsetIsCompensated) {
  const int domain = 175;
  const std::string extra =
      "  - {name: cam9, source: {type: synthetic, persons: 2, seed: 5, fps: 10}, calibration: "
      "{file: " +
      calibration() + ", camera: cam3}}\n";
  mvpd_test::Child inference({kMvpd, "--config", inference_rig(domain)}, dir_.file("inference"));
  auto capture = std::make_unique<mvpd_test::Child>(
      std::vector<std::string>{kMvpd, "--config", capture_rig(domain, "jpeg", extra)},
      dir_.file("capture1"));
  auto streaming = [](const json& s) {
    for (const char* c : {"cam0", "cam1", "cam2"}) {
      const json* cam = camera(s, c);
      if (cam == nullptr || (*cam)["state"] != "streaming" || (*cam)["frames"] == 0) return false;
    }
    return s["state"] == "running";
  };
  auto up = wait_status(domain, streaming, 90s);
  ASSERT_TRUE(up.has_value()) << inference.err() << "\ncapture:\n" << capture->err();
  const json* cam0 = camera(*up, "cam0");
  ASSERT_TRUE(cam0->contains("source")) << *up;
  EXPECT_EQ((*cam0)["source"]["pid"].get<std::int64_t>(), capture->pid()) << *up;
  EXPECT_NEAR((*cam0)["clock_offset_ms"].get<double>(), 0.0, 20.0) << "one host: about 0";
  EXPECT_FALSE(camera(*up, "cam2")->contains("source")) << "cam2 is local";
  // cam9 is not in the inference rig: ignored, counted and logged, never a crash.
  for (int i = 0; i < 100 && inference.err().find("camera 'cam9' are ignored") == std::string::npos;
       ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_NE(inference.err().find("camera 'cam9' are ignored"), std::string::npos)
      << inference.err();

  capture.reset();  // SIGKILL: the capture node vanishes without a goodbye
  auto lost = wait_status(
      domain,
      [](const json& s) {
        const json* c = camera(s, "cam0");
        return s["state"] == "degraded" && c != nullptr && (*c)["state"] != "streaming";
      },
      30s);
  ASSERT_TRUE(lost.has_value()) << inference.err();
  EXPECT_EQ((*camera(*lost, "cam2"))["state"], "streaming") << *lost;
  ASSERT_TRUE(inference.running()) << inference.err();

  mvpd_test::Child again({kMvpd, "--config", capture_rig(domain, "jpeg", extra)},
                         dir_.file("capture2"), {"MVPD_TEST_FRAME_CLOCK_OFFSET_MS=3000"});
  auto back = wait_status(
      domain,
      [&](const json& s) {
        const json* c = camera(s, "cam0");
        return streaming(s) && c != nullptr && c->contains("source") &&
               (*c)["source"]["pid"].get<std::int64_t>() == again.pid();
      },
      90s);
  ASSERT_TRUE(back.has_value()) << "no recovery\n" << inference.err() << "\n" << again.err();
  EXPECT_NEAR((*camera(*back, "cam0"))["clock_offset_ms"].get<double>(), -3000.0, 20.0) << *back;
  // Poses again: frame sets of the remote and the local camera form despite the 3 s offset.
  const std::uint64_t before = (*back)["frames_published"].get<std::uint64_t>();
  auto more = wait_status(
      domain,
      [&](const json& s) { return s["frames_published"].get<std::uint64_t>() > before + 3; }, 60s);
  EXPECT_TRUE(more.has_value()) << "no poses after the restart\n" << inference.err();
  stop(again);
  stop(inference);
}

// Bad `source: dds` settings and roles are refused before anything starts: exit 2 with the file
// and line named. Catches a missing key that would subscribe to nothing, and a capture node
// that would try to relay remote cameras.
TEST_F(FramesTest, BadDdsSourcesExitTwoWithTheirPlace) {
  const std::string cal = ", calibration: {file: " + calibration() + ", camera: cam0}}\n";
  const std::string no_camera =
      dir_.write("a.yaml", "cameras:\n  - {name: a, source: {type: dds, rig: cap}" + cal);
  auto r = mvpd_test::run({kMvpd, "--config", no_camera});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("a.yaml:2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("needs 'camera'"), std::string::npos) << r.err;

  const std::string unknown = dir_.write(
      "b.yaml",
      "cameras:\n  - {name: a, source: {type: dds, rig: cap, camera: c, device: x}" + cal);
  r = mvpd_test::run({kMvpd, "--config", unknown});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("b.yaml:2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("device"), std::string::npos) << r.err;

  const std::string twice = dir_.write(
      "c.yaml", "cameras:\n  - {name: a, source: {type: dds, rig: cap, camera: c}" + cal +
                    "  - {name: b, source: {type: dds, rig: cap, camera: c}" + cal);
  r = mvpd_test::run({kMvpd, "--config", twice});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("c.yaml:3:"), std::string::npos) << r.err;

  const std::string relay =
      dir_.write("d.yaml", "cameras:\n  - {name: a, source: {type: dds, rig: cap, camera: c}" +
                               cal + "service: {role: capture}\n");
  r = mvpd_test::run({kMvpd, "--config", relay});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("d.yaml:2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("service.role is capture"), std::string::npos) << r.err;

  const std::string no_model =
      dir_.write("e.yaml", "cameras:\n  - {name: a, source: {type: dds, rig: cap, camera: c}" +
                               cal + "service: {role: inference}\n");
  r = mvpd_test::run({kMvpd, "--config", no_model});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("e.yaml:3:"), std::string::npos) << r.err;
}

}  // namespace
