// GigE Vision tests against Aravis's own fake cameras: the GigE Vision fake camera (real GVCP and
// GVSP over UDP on 127.0.0.1, opened by address: no discovery packet) and the in-process Fake
// interface. Run inside scripts/test.sh's private network namespace.
#include <arv.h>
#include <gio/gio.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <opencv2/core.hpp>
#include <thread>

#include "../../capture/src/glib_error.hpp"  // capture-private: the classifier under test
#include "capture_util.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/capture/gige.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/testing/fake_gige_camera.hpp"

namespace {

using namespace mvpd::capture;
using namespace mvpd::capture::testing;
using mvpd::ErrorCode;
using mvpd::Result;
namespace cap = mvpd::capture;

// The GigE part of a source's options, for the tests to edit.
GigeOptions& gige(cap::SourceOptions& c) {
  return std::get<GigeOptions>(c.device);
}

cap::SourceOptions gige_config() {
  cap::SourceOptions c;
  c.device = GigeOptions{};
  gige(c).address = "127.0.0.1";
  c.pixel_format = "mono8";
  c.width = 128;
  c.height = 96;
  c.fps = 50;
  c.buffers = 6;
  gige(c).packet_size = 1400;
  return c;
}

Result<Frame> next_frame(Source& s, int tries = 25) {
  for (int i = 0;; ++i) {
    auto f = s.next(200);
    if (f.ok() || f.error().code != ErrorCode::kTimeout || i >= tries) return f;
  }
}

// True inside a private network namespace with nothing but loopback: only there may a test let
// Aravis broadcast (opening by serial number).
bool only_loopback() {
  std::ifstream dev("/proc/net/dev");
  std::string line;
  int interfaces = 0;
  bool other = false;
  while (std::getline(dev, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    ++interfaces;
    std::string name = line.substr(0, colon);
    name.erase(0, name.find_first_not_of(' '));
    if (name != "lo") other = true;
  }
  return interfaces > 0 && !other;
}

// Catches: opening by address, ROI/pixel format/rate not applied, frames not arriving over GVSP,
// frame ids or timestamps missing.
TEST(Gige, FakeGvCameraStreamsOverLoopback) {
  auto fake = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-1");
  ASSERT_TRUE(fake.ok()) << fake.error().message;
  GigeSource src("gige0", 0, gige_config());
  auto s = src.open();
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(src.geometry().width, 128);
  EXPECT_EQ(src.geometry().height, 96);
  EXPECT_EQ(src.geometry().format, PixelFormat::kGray8);
  EXPECT_NE(src.device_id().find("MVPD-TEST-1"), std::string::npos) << src.device_id();
  ASSERT_TRUE(src.start().ok());
  std::uint64_t last_seq = 0;
  for (int i = 0; i < 5; ++i) {
    auto f = next_frame(src);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_EQ(f->width, 128);
    EXPECT_EQ(f->height, 96);
    if (i > 0) EXPECT_GT(f->seq, last_seq);
    last_seq = f->seq;
    EXPECT_GT(f->host_ts_ns, 0);
  }
  EXPECT_EQ(src.counters().frames.load(), 5u);
  src.close();
}

// Catches the GigE flake's cause: a second fake camera on a GVCP port that is already
// taken (Aravis logs the failed bind but calls the camera running) being handed to a test, whose
// client then talks to the other camera and fails with "Controller privilege required for
// streaming control". The second start must fail, naming the port; the first keeps serving.
TEST(Gige, SecondFakeCameraOnATakenPortIsRefused) {
  auto first = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-7");
  ASSERT_TRUE(first.ok()) << first.error().message;
  auto second = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-8");
  ASSERT_FALSE(second.ok()) << "a fake camera that cannot bind 127.0.0.1:3956 was called running";
  EXPECT_EQ(second.error().code, ErrorCode::kUnavailable);
  EXPECT_NE(second.error().message.find("127.0.0.1:3956"), std::string::npos)
      << second.error().message;
  GigeSource src("gige0", 0, gige_config());
  ASSERT_TRUE(src.open().ok()) << "the first camera stopped serving";
  EXPECT_NE(src.device_id().find("MVPD-TEST-7"), std::string::npos) << src.device_id();
  src.close();
}

// Catches: software trigger not wired (no frame without a trigger, one per trigger).
TEST(Gige, SoftwareTrigger) {
  auto fake = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-2");
  ASSERT_TRUE(fake.ok());
  auto c = gige_config();
  c.trigger = cap::TriggerMode::kSoftware;
  GigeSource src("gige0", 0, c);
  ASSERT_TRUE(src.open().ok());
  ASSERT_TRUE(src.start().ok());
  auto none = src.next(300);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::kTimeout) << "frame without a trigger";
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(src.software_trigger().ok());
    auto f = next_frame(src, 10);
    ASSERT_TRUE(f.ok()) << f.error().message;
  }
  src.close();
}

// Catches: software-triggered cameras not being fired together by the pipeline (no sets), or
// trigger-index matching failing across two different cameras.
TEST(Gige, PipelineFiresSoftwareTriggersForAllCameras) {
  auto fake = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-5");
  ASSERT_TRUE(fake.ok());
  arv_enable_interface("Fake");
  auto gv = gige_config();
  gv.trigger = cap::TriggerMode::kSoftware;
  gv.fps = 20;
  auto inproc = gige_config();
  gige(inproc).address.clear();
  gige(inproc).camera_name = "Fake_1";
  gige(inproc).packet_size = 0;
  inproc.trigger = cap::TriggerMode::kSoftware;
  inproc.fps = 20;
  std::vector<std::unique_ptr<Source>> sources;
  sources.push_back(std::make_unique<GigeSource>("gv", 0, gv));
  sources.push_back(std::make_unique<GigeSource>("inproc", 1, inproc));
  SynchronizerOptions so;
  so.match = cap::SyncMatch::kTrigger;
  so.max_wait_ns = 500'000'000;
  CapturePipeline p(std::move(sources), so, 8, cap::RingPolicy::kBlockProducer);
  ASSERT_TRUE(p.start().ok());
  FrameSet set;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(p.pop(set, 3000)) << "no triggered set " << i;
  p.stop();
  EXPECT_GE(p.synchronizer().stats().sets_emitted, 5u);
}

// Catches: a vanished camera (control channel lost) not being reported and reconnected.
TEST(Gige, ControlChannelLossIsRecovered) {
  auto started = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-3");
  ASSERT_TRUE(started.ok()) << started.error().message;
  auto fake = std::make_unique<FakeGigeCamera>(std::move(started.value()));
  std::vector<std::unique_ptr<Source>> sources;
  sources.push_back(std::make_unique<GigeSource>("gige0", 0, gige_config()));
  SynchronizerOptions so;
  PipelineOptions po;
  po.wait_timeout_ms = 200;
  CapturePipeline p(std::move(sources), so, 4, cap::RingPolicy::kKeepNewest, po);
  ASSERT_TRUE(p.start().ok());
  FrameSet set;
  ASSERT_TRUE(p.pop(set, 3000));
  fake.reset();  // the camera disappears
  const auto t0 = std::chrono::steady_clock::now();
  while (p.camera_status()[0].state == CameraState::kStreaming &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(15)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_NE(p.camera_status()[0].state, CameraState::kStreaming) << "loss never noticed";
  auto restarted = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-3");
  ASSERT_TRUE(restarted.ok()) << restarted.error().message;
  fake = std::make_unique<FakeGigeCamera>(std::move(restarted.value()));
  const auto t1 = std::chrono::steady_clock::now();
  while (p.camera_status()[0].counters.reconnects == 0 &&
         std::chrono::steady_clock::now() - t1 < std::chrono::seconds(15)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(p.camera_status()[0].counters.reconnects, 1u);
  EXPECT_TRUE(p.pop(set, 3000));
  p.stop();
}

// Catches: a wrong address not failing cleanly (kUnavailable, address named, nothing leaked).
TEST(Gige, NoCameraAtAddress) {
  auto c = gige_config();
  gige(c).address = "127.0.0.2";
  GigeSource src("gige0", 0, c);
  auto s = src.open();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kUnavailable);
  EXPECT_NE(s.error().message.find("127.0.0.2"), std::string::npos);
}

// Catches a GVCP timeout (a camera that stops answering: a network hiccup) being reported as
// bad input, which made mvpd exit 2 ("fix your config") instead of 1 (runtime failure). The
// camera here answers the first controller only, so the second one's register writes while it
// applies the rig's settings go unanswered and time out, exactly as on a lossy link.
TEST(Gige, GvcpTimeoutWhileApplyingSettingsIsARuntimeFailure) {
  auto fake = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-6");
  ASSERT_TRUE(fake.ok()) << fake.error().message;
  GigeSource controller("a", 0, gige_config());
  ASSERT_TRUE(controller.open().ok());
  GigeSource unanswered("b", 1, gige_config());
  auto s = unanswered.open();
  ASSERT_FALSE(s.ok()) << "the camera answered a second controller";
  EXPECT_EQ(s.error().code, ErrorCode::kTimeout) << s.error().message;
  EXPECT_NE(s.error().message.find("timeout"), std::string::npos) << s.error().message;
  EXPECT_EQ(mvpd::exit_status(s.error()), mvpd::kExitFailure) << s.error().message;
  controller.close();
}

// Catches the classifier mapping by message or lumping domains together: every Aravis/GLib error
// class gets the code that says what the caller can do.
TEST(GigeErrors, GErrorsAreClassifiedByDomainAndCode) {
  struct Case {
    GQuark domain;
    int code;
    ErrorCode want;
  };
  const Case cases[] = {
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_TIMEOUT, ErrorCode::kTimeout},
      {G_IO_ERROR, G_IO_ERROR_TIMED_OUT, ErrorCode::kTimeout},
      {G_IO_ERROR, G_IO_ERROR_CONNECTION_REFUSED, ErrorCode::kIo},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_NOT_FOUND, ErrorCode::kNotFound},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_PROTOCOL_ERROR, ErrorCode::kUnavailable},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_TRANSFER_ERROR, ErrorCode::kUnavailable},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_NOT_CONTROLLER, ErrorCode::kUnavailable},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_NOT_CONNECTED, ErrorCode::kUnavailable},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_FEATURE_NOT_FOUND, ErrorCode::kInvalidInput},
      {ARV_DEVICE_ERROR, ARV_DEVICE_ERROR_PROTOCOL_ERROR_INVALID_PARAMETER,
       ErrorCode::kInvalidInput},
      {ARV_GC_ERROR, ARV_GC_ERROR_OUT_OF_RANGE, ErrorCode::kInvalidInput},
      {ARV_GC_ERROR, ARV_GC_ERROR_ENUM_ENTRY_NOT_FOUND, ErrorCode::kInvalidInput},
      {g_quark_from_static_string("some-other-domain"), 3, ErrorCode::kUnavailable},
  };
  for (const Case& c : cases) {
    GError* e = g_error_new(c.domain, c.code, "message %d", c.code);
    EXPECT_EQ(classify_gerror(e), c.want) << g_quark_to_string(c.domain) << " " << c.code;
    const mvpd::Error err = take_gerror(e, "setting x");
    EXPECT_EQ(e, nullptr) << "not freed";
    EXPECT_EQ(err.code, c.want);
    EXPECT_EQ(err.message, "setting x: message " + std::to_string(c.code));
  }
  // Timeouts and I/O are runtime failures (exit 1), only refused settings are bad input (2).
  EXPECT_EQ(mvpd::exit_status(ErrorCode::kTimeout), mvpd::kExitFailure);
  EXPECT_EQ(mvpd::exit_status(ErrorCode::kIo), mvpd::kExitFailure);
  EXPECT_EQ(mvpd::exit_status(ErrorCode::kUnavailable), mvpd::kExitFailure);
}

// Catches: opening by serial number not working (discovery; Aravis itself matches only ids,
// "vendor-serial" and addresses, not the bare serial a rig gives). Only inside a private
// namespace, where the discovery broadcast stays on loopback.
TEST(Gige, OpenBySerialInsidePrivateNamespace) {
  if (!only_loopback()) GTEST_SKIP() << "not in a private network namespace: no broadcasts";
  auto fake = FakeGigeCamera::start("127.0.0.1", "MVPD-TEST-4");
  ASSERT_TRUE(fake.ok());
  auto c = gige_config();
  gige(c).address.clear();
  gige(c).serial = "MVPD-TEST-4";
  GigeSource src("gige0", 0, c);
  auto s = src.open();
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_NE(src.device_id().find("MVPD-TEST-4"), std::string::npos) << src.device_id();
  src.close();
  // A serial nobody has is a camera that is not there (yet): retried, not bad input.
  gige(c).serial = "MVPD-NOBODY";
  GigeSource missing("gige1", 0, c);
  auto m = missing.open();
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kUnavailable) << m.error().message;
  EXPECT_NE(m.error().message.find("MVPD-NOBODY"), std::string::npos) << m.error().message;
}

struct BayerCase {
  const char* format;
};
class GigeFakeInterface : public ::testing::TestWithParam<BayerCase> {};

// Catches: wrong debayering (OpenCV names Bayer patterns by the second row) and pixel formats
// not set: the in-process Fake camera delivers each format, converted to bgr8 (or gray8).
TEST_P(GigeFakeInterface, PixelFormats) {
  arv_enable_interface("Fake");
  auto c = gige_config();
  gige(c).address.clear();
  gige(c).camera_name = "Fake_1";
  c.pixel_format = GetParam().format;
  c.width = 64;
  c.height = 64;
  gige(c).packet_size = 0;
  GigeSource src("fake", 0, c);
  auto s = src.open();
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_TRUE(src.start().ok());
  auto f = next_frame(src);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->format,
            std::string(GetParam().format) == "mono8" ? PixelFormat::kGray8 : PixelFormat::kBgr8);
  EXPECT_EQ(f->width, 64);
  src.close();
}
INSTANTIATE_TEST_SUITE_P(All, GigeFakeInterface,
                         ::testing::Values(BayerCase{"mono8"}, BayerCase{"bayer_rg8"},
                                           BayerCase{"bayer_gr8"}, BayerCase{"bayer_bg8"},
                                           BayerCase{"rgb8"}),
                         [](const auto& info) { return std::string(info.param.format); });

}  // namespace

namespace {

using namespace mvpd::capture;

// Catches: Bayer patterns mapped to the wrong OpenCV code (a classic: OpenCV names them by the
// second row), which swaps red and blue or shifts green. A scene of pure red, green and blue
// stripes is mosaiced by hand for each GenICam pattern and must come back with the same colours.
TEST(GigeConvert, BayerPatternsDebayerToTheRightColours) {
  const int w = 48, h = 12;
  auto colour = [](int x) {  // BGR
    return x < 16 ? cv::Vec3b(0, 0, 255) : x < 32 ? cv::Vec3b(0, 255, 0) : cv::Vec3b(255, 0, 0);
  };
  struct Case {
    PixelFormat format;
    const char* rows[2];  // channel letter per (y%2, x%2)
  };
  const Case cases[] = {{PixelFormat::kBayerRg8, {"RG", "GB"}},
                        {PixelFormat::kBayerGr8, {"GR", "BG"}},
                        {PixelFormat::kBayerBg8, {"BG", "GR"}}};
  for (const Case& c : cases) {
    std::vector<std::uint8_t> raw(w * h), out(w * h * 3);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const char ch = c.rows[y % 2][x % 2];
        const int idx = ch == 'B' ? 0 : ch == 'G' ? 1 : 2;
        raw[y * w + x] = colour(x)[idx];
      }
    }
    ASSERT_TRUE(convert_genicam(c.format, raw.data(), w, h, out.data()).ok());
    for (int x : {6, 24, 40}) {  // stripe centres, away from edges
      const std::uint8_t* p = &out[(6 * w + x) * 3];
      const cv::Vec3b want = colour(x);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(p[k], want[k], 10) << to_string(c.format) << " x=" << x << " channel " << k;
      }
    }
  }
  // RGB8 becomes BGR; Mono8 is copied.
  const std::uint8_t rgb[3] = {10, 20, 30};
  std::uint8_t bgr[3];
  ASSERT_TRUE(convert_genicam(PixelFormat::kRgb8, rgb, 1, 1, bgr).ok());
  EXPECT_EQ(bgr[0], 30);
  EXPECT_EQ(bgr[2], 10);
}

}  // namespace
