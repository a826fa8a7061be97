// mvpd::viewer: the scene document from a rig, the stream's JSON messages, and the hub over real
// Cyclone DDS (publisher and hub in this process, loopback only, in scripts/test.sh's network
// namespace). The page itself is tested in a real browser by browser_test.mjs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "mvpd/calibration/camera.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/transport/preview.hpp"
#include "mvpd/transport/publisher.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/transport/synthetic.hpp"
#include "mvpd/viewer/hub.hpp"
#include "mvpd/viewer/messages.hpp"
#include "mvpd/viewer/scene.hpp"
#include "mvpd_test/process.hpp"

namespace {

namespace fs = std::filesystem;
namespace tp = mvpd::transport;
using namespace std::chrono_literals;

mvpd::config::RigConfig demo_rig() {
  mvpd::Diagnostics d;
  auto rig = mvpd::config::load_rig_config(
      (fs::path(MVPD_SOURCE_DIR) / "config/examples/demo.yaml").string(), d);
  EXPECT_TRUE(rig.ok()) << (rig.ok() ? "" : rig.error().message);
  return std::move(rig).value();
}

// Catches a scene document whose cameras are not the rig's calibration (the page would draw
// frustums and project skeletons with other numbers than the daemon), or whose check pixel is
// not MvP's projection of the volume centre, or a volume that is not the model's space.
TEST(Scene, DemoCamerasAndModelVolume) {
  const auto rig = demo_rig();
  auto volume = mvpd::viewer::capture_volume(rig);
  ASSERT_TRUE(volume.ok()) << volume.error().message;
  EXPECT_EQ(volume->source, "model");
  const auto doc = nlohmann::json::parse(mvpd::viewer::scene_json(rig, *volume));
  EXPECT_EQ(doc["rig"], "demo");
  ASSERT_EQ(doc["cameras"].size(), rig.cameras.size());
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto& cam = rig.cameras[i].calibration;
    const auto& j = doc["cameras"][i];
    EXPECT_EQ(j["name"], rig.cameras[i].name);
    EXPECT_EQ(j["width"], cam.width);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        EXPECT_DOUBLE_EQ(j["K"][r][c].get<double>(), cam.K[r][c]);
        EXPECT_DOUBLE_EQ(j["R"][r][c].get<double>(), cam.R[r][c]);
      }
    for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(j["t"][k].get<double>(), cam.t[k]);
    const auto uv = mvpd::calib::project_point(cam, volume->center_mm);
    EXPECT_DOUBLE_EQ(j["check"]["pixel"][0].get<double>(), uv[0]);
    EXPECT_DOUBLE_EQ(j["check"]["pixel"][1].get<double>(), uv[1]);
    // The demo cameras all see the volume centre: a sign or axis error would put it off-image.
    EXPECT_GT(uv[0], 0);
    EXPECT_LT(uv[0], cam.width);
  }
  EXPECT_EQ(doc["preview"]["enabled"], false);
}

// Catches the fallback volume (no model) not enclosing the cameras or not standing on the floor.
TEST(Scene, VolumeFromCamerasWithoutModel) {
  auto rig = demo_rig();
  rig.inference.enabled = false;
  auto volume = mvpd::viewer::capture_volume(rig);
  ASSERT_TRUE(volume.ok());
  EXPECT_EQ(volume->source, "cameras");
  EXPECT_DOUBLE_EQ(volume->center_mm[2] - volume->size_mm[2] / 2, 0.0);
  for (const auto& c : rig.cameras) {
    const auto p = c.calibration.center();
    for (int k = 0; k < 2; ++k) {
      EXPECT_LE(std::abs(p[k] - volume->center_mm[k]), volume->size_mm[k] / 2 + 1e-6);
    }
  }
}

// Catches joints, ids or states lost or mangled on the way to the browser, and a non-finite
// value producing text that JSON.parse rejects (the page would stop drawing).
TEST(Messages, FrameRoundTripsThroughJson) {
  tp::PoseFrame f = tp::make_synthetic_frame("r", 42, 3, 123456789);
  f.publish_ns = 123456999;
  f.persons[1].joints[2].x = std::numeric_limits<float>::quiet_NaN();
  const auto j = nlohmann::json::parse(mvpd::viewer::frame_json(f, 123457000));
  EXPECT_EQ(j["type"], "frame");
  EXPECT_EQ(j["seq"], 42);
  EXPECT_EQ(j["receive_ns"], 123457000);
  ASSERT_EQ(j["persons"].size(), 3u);
  for (std::size_t p = 0; p < 3; ++p) {
    const auto& jp = j["persons"][p];
    EXPECT_EQ(jp["id"], f.persons[p].id);
    EXPECT_EQ(jp["state"], "confirmed");
    ASSERT_EQ(jp["joints"].size(), 4 * f.persons[p].joints.size());
    for (std::size_t k = 0; k < f.persons[p].joints.size(); ++k) {
      const auto& q = f.persons[p].joints[k];
      if (p == 1 && k == 2) {
        EXPECT_TRUE(jp["joints"][4 * k].is_null());
      } else {
        EXPECT_NEAR(jp["joints"][4 * k].get<double>(), q.x, 6e-5);
      }
      EXPECT_NEAR(jp["joints"][4 * k + 1].get<double>(), q.y, 6e-5);
      EXPECT_NEAR(jp["joints"][4 * k + 2].get<double>(), q.z, 6e-5);
      EXPECT_NEAR(jp["joints"][4 * k + 3].get<double>(), q.confidence, 6e-4);
    }
  }
}

// Collects what the hub hands to its sink.
struct Collected {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<nlohmann::json> messages;

  void add(const std::string& m) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      messages.push_back(nlohmann::json::parse(m));
    }
    cv.notify_all();
  }
  // Waits until `pred(messages)` holds, at most `timeout`.
  template <typename P>
  bool wait(P pred, std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return pred(messages); });
  }
};

std::size_t count_type(const std::vector<nlohmann::json>& ms, const std::string& type) {
  std::size_t n = 0;
  for (const auto& m : ms) n += m["type"] == type;
  return n;
}

tp::Options options_for(const std::string& name) {
  tp::Options o;
  o.domain = 13;
  const std::string base = "test/v" + std::to_string(getpid()) + "/" + name;
  o.pose_topic = base + "/poses";
  o.skeleton_topic = base + "/skeleton";
  o.status_topic = base + "/status";
  o.preview_topic = base + "/preview";
  o.cyclonedds_xml = tp::kLoopbackXml;
  // Reliable with room for the test's burst: the frame count below is exact.
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = 16;
  return o;
}

tp::CameraPreview preview_of(const std::string& camera, std::uint64_t seq, std::size_t bytes) {
  tp::CameraPreview p;
  p.rig = "r";
  p.camera = camera;
  p.seq = seq;
  p.width = 32;
  p.height = 18;
  p.source_width = 960;
  p.source_height = 540;
  p.jpeg.assign(bytes, static_cast<std::uint8_t>(seq));
  return p;
}

// Catches the preview topic losing the key (KEEP_LAST 1 would then keep one image for the whole
// rig, and a reader that is a moment late would see only the last camera): three images of two
// cameras written before the reader takes any leave exactly the newest of each camera.
TEST(PreviewTopic, KeepsTheNewestImageOfEachCamera) {
  const tp::Options o = options_for("keyed");
  tp::ReaderTopics topics;
  topics.skeleton = false;
  topics.preview = true;
  auto reader = tp::PoseReader::create(o, topics);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  auto previews = tp::PreviewPublisher::create(o);
  ASSERT_TRUE(previews.ok()) << previews.error().message;
  for (int i = 0; i < 100 && (*previews)->matched_subscribers() < 1; ++i)
    std::this_thread::sleep_for(50ms);
  ASSERT_EQ((*previews)->matched_subscribers(), 1);
  ASSERT_TRUE((*previews)->publish(preview_of("camA", 1, 100)).ok());
  ASSERT_TRUE((*previews)->publish(preview_of("camB", 2, 200)).ok());
  ASSERT_TRUE((*previews)->publish(preview_of("camA", 3, 300)).ok());
  std::this_thread::sleep_for(500ms);  // all three delivered on loopback before the first take
  std::map<std::string, std::uint64_t> newest;
  while (true) {
    auto p = (*reader)->take_preview(200ms);
    ASSERT_TRUE(p.ok());
    if (!*p) break;
    EXPECT_EQ((*p)->jpeg.size(), 100 * (*p)->seq);
    EXPECT_EQ((*p)->source_width, 960u);
    newest[(*p)->camera] = (*p)->seq;
  }
  EXPECT_EQ(newest, (std::map<std::string, std::uint64_t>{{"camA", 3}, {"camB", 2}}));
}

// Catches the hub missing a topic (skeleton, status, preview or frames), the preview topic
// keeping one image for all cameras instead of one per camera (it must be keyed), late browsers
// not getting the skeleton and images (snapshot), and previews over the size bound being sent.
TEST(Hub, ForwardsEveryTopicAndKeepsTheLatestImagePerCamera) {
  const tp::Options o = options_for("hub");
  Collected got;
  auto hub = mvpd::viewer::ViewerHub::create(o, [&got](const std::string& m) { got.add(m); });
  ASSERT_TRUE(hub.ok()) << hub.error().message;
  auto pub = tp::PosePublisher::create(o);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  auto previews = tp::PreviewPublisher::create(o);
  ASSERT_TRUE(previews.ok()) << previews.error().message;
  ASSERT_TRUE(*(*pub)->wait_for_subscribers(1, 10s));
  // Best effort: wait for the preview reader to match before writing.
  for (int i = 0; i < 100 && (*previews)->matched_subscribers() < 1; ++i)
    std::this_thread::sleep_for(50ms);
  ASSERT_EQ((*previews)->matched_subscribers(), 1);

  ASSERT_TRUE((*pub)->publish_skeleton(tp::panoptic15_skeleton("r")).ok());
  tp::PipelineStatus status;
  status.rig = "r";
  status.state = "running";
  status.cameras.push_back({"camA", 10, 100, 1});
  // Status is best effort, and its reader may match a moment after the pose reader: published
  // until one arrives (as the daemon does, once a second).
  bool status_seen = false;
  for (int i = 0; i < 50 && !status_seen; ++i) {
    ASSERT_TRUE((*pub)->publish_status(status).ok());
    status_seen = got.wait([](const auto& ms) { return count_type(ms, "status") >= 1; }, 0s) ||
                  got.wait([](const auto& ms) { return count_type(ms, "status") >= 1; }, 1s);
  }
  ASSERT_TRUE(status_seen) << "no status message from the hub";
  ASSERT_TRUE((*previews)->publish(preview_of("camA", 1, 1000)).ok());
  ASSERT_TRUE((*previews)->publish(preview_of("camB", 2, 2000)).ok());
  ASSERT_TRUE((*previews)->publish(preview_of("camA", 3, 3000)).ok());
  auto too_big = (*previews)->publish(preview_of("camC", 4, tp::kMaxPreviewBytes + 1));
  ASSERT_FALSE(too_big.ok());
  EXPECT_EQ(too_big.error().code, mvpd::ErrorCode::kInvalidInput);
  for (std::uint64_t seq = 1; seq <= 5; ++seq)
    ASSERT_TRUE((*pub)->publish(tp::make_synthetic_frame("r", seq, 2, 0)).ok());

  ASSERT_TRUE(got.wait(
      [](const auto& ms) {
        return count_type(ms, "frame") == 5 && count_type(ms, "skeleton") == 1 &&
               count_type(ms, "status") >= 1 && count_type(ms, "preview") >= 2;
      },
      20s))
      << "frames " << count_type(got.messages, "frame") << ", skeletons "
      << count_type(got.messages, "skeleton") << ", previews "
      << count_type(got.messages, "preview");
  auto a = (*hub)->latest_preview("camA");
  auto b = (*hub)->latest_preview("camB");
  ASSERT_TRUE(a && b) << "one preview per camera must be kept";
  EXPECT_EQ(b->size(), 2000u);
  // camA's newest image arrives eventually (best effort on loopback: it does here).
  ASSERT_TRUE(got.wait(
      [](const auto& ms) {
        for (const auto& m : ms)
          if (m["type"] == "preview" && m["seq"] == 3) return true;
        return false;
      },
      10s));
  EXPECT_EQ((*hub)->latest_preview("camA")->size(), 3000u);
  EXPECT_FALSE((*hub)->latest_preview("camC"));

  const auto snapshot = nlohmann::json::parse((*hub)->snapshot_json());
  EXPECT_EQ(count_type(snapshot.get<std::vector<nlohmann::json>>(), "skeleton"), 1u);
  EXPECT_EQ(count_type(snapshot.get<std::vector<nlohmann::json>>(), "preview"), 2u);
  const auto c = (*hub)->counters();
  EXPECT_EQ(c.frames, 5u);
  EXPECT_EQ(c.persons_last, 2u);
  std::lock_guard<std::mutex> lock(got.mutex);
  for (const auto& m : got.messages) {
    if (m["type"] == "frame") EXPECT_EQ(m["persons"].size(), 2u);
  }
}

}  // namespace

namespace {

// Catches `mvpctl view` crashing, hanging or exiting 0/1 on input the user must fix: a missing
// or broken rig and a bad --listen address are one sentence naming the place and exit 2.
TEST(Cli, BadInputIsExitTwoWithOneSentence) {
  auto none = mvpd_test::run({MVPCTL_PATH, "view"});
  EXPECT_EQ(none.exit_code, 2) << none.err;
  auto missing = mvpd_test::run({MVPCTL_PATH, "view", "--config", "/nonexistent/rig.yaml"});
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
  EXPECT_NE(missing.err.find("/nonexistent/rig.yaml"), std::string::npos) << missing.err;
  const std::string demo = (fs::path(MVPD_SOURCE_DIR) / "config/examples/demo.yaml").string();
  auto listen = mvpd_test::run(
      {MVPCTL_PATH, "view", "--config", demo, "--listen", "localhost:http", "--loopback"});
  EXPECT_EQ(listen.exit_code, 2) << listen.err;
  EXPECT_NE(listen.err.find("--listen"), std::string::npos) << listen.err;
  auto assets = mvpd_test::run(
      {MVPCTL_PATH, "view", "--config", demo, "--assets", "/nonexistent", "--loopback"});
  EXPECT_EQ(assets.exit_code, 2) << assets.err;
  EXPECT_NE(assets.err.find("--assets"), std::string::npos) << assets.err;
}

}  // namespace
