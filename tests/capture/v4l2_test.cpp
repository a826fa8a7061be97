#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "capture_util.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/testing/v4l2_emulator.hpp"
#include "mvpd/capture/v4l2.hpp"

namespace {

using namespace mvpd::capture;
using namespace mvpd::capture::testing;
using mvpd::ErrorCode;
using mvpd::Result;
namespace cap = mvpd::capture;

cap::SourceOptions v4l2_config(const std::string& format, int w = 64, int h = 48,
                               double fps = 100) {
  cap::SourceOptions c;
  c.device = V4l2Options{"/dev/video0"};
  c.pixel_format = format;
  c.width = w;
  c.height = h;
  c.fps = fps;
  c.buffers = 4;
  return c;
}

// Waits for the next good frame, skipping timeouts (the emulated sensor runs in real time).
Result<Frame> next_frame(Source& s, int tries = 50) {
  for (int i = 0;; ++i) {
    auto f = s.next(200);
    if (f.ok() || f.error().code != ErrorCode::kTimeout || i >= tries) return f;
  }
}

struct FormatCase {
  const char* name;
  std::uint32_t fourcc;
  PixelFormat delivered;
};

class V4l2Formats : public ::testing::TestWithParam<FormatCase> {};

// Catches: wrong negotiation or conversion for each pixel format (the emulated sensor writes a
// known pattern; every converter must reproduce it exactly, MJPEG within JPEG error).
TEST_P(V4l2Formats, NegotiatesAndConvertsThePattern) {
  const FormatCase& fc = GetParam();
  V4l2Emulator emu;
  V4l2Source src("cam0", 0, v4l2_config(fc.name), emu);
  ASSERT_TRUE(src.open().ok());
  EXPECT_EQ(emu.current_fourcc(), fc.fourcc);
  EXPECT_EQ(src.geometry().format, fc.delivered);
  EXPECT_NEAR(emu.current_fps(), 100, 1e-6);
  EXPECT_GE(src.buffer_count(), 4);
  ASSERT_TRUE(src.start().ok());
  auto f = next_frame(src);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->width, 64);
  EXPECT_EQ(f->height, 48);
  EXPECT_EQ(f->camera, 0);
  EXPECT_GT(f->host_ts_ns, 0);
  EXPECT_LE(f->device_ts_ns, f->host_ts_ns);  // driver stamps before we dequeue (same clock)
  const int bpp = bytes_per_pixel(f->format);
  // YUV formats: the expected image is the pattern through BT.601 (what every V4L2 YUV camera
  // means), computed independently from a raw buffer built here.
  cv::Mat yuv_expected;
  if (fc.fourcc == V4L2_PIX_FMT_YUYV || fc.fourcc == V4L2_PIX_FMT_NV12) {
    const auto seq = static_cast<std::uint32_t>(f->seq);
    if (fc.fourcc == V4L2_PIX_FMT_YUYV) {
      cv::Mat raw(48, 64, CV_8UC2);
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x)
          raw.at<cv::Vec2b>(y, x) = {V4l2Emulator::pattern(seq, x, y), 128};
      cv::cvtColor(raw, yuv_expected, cv::COLOR_YUV2BGR_YUYV);
    } else {
      cv::Mat raw(72, 64, CV_8UC1, cv::Scalar(128));
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) raw.at<std::uint8_t>(y, x) = V4l2Emulator::pattern(seq, x, y);
      cv::cvtColor(raw, yuv_expected, cv::COLOR_YUV2BGR_NV12);
    }
  }
  int worst = 0;
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const int v = V4l2Emulator::pattern(static_cast<std::uint32_t>(f->seq), x, y);
      const std::uint8_t* p = f->data() + y * f->stride + x * bpp;
      int expect[3] = {v, v, v};
      if (fc.fourcc == V4L2_PIX_FMT_RGB24) {  // R=v, G=v^0x55, B=255-v, delivered as BGR
        expect[0] = 255 - v;
        expect[1] = v ^ 0x55;
        expect[2] = v;
      } else if (!yuv_expected.empty()) {
        const auto e = yuv_expected.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) expect[k] = e[k];
      }
      for (int k = 0; k < bpp; ++k) worst = std::max(worst, std::abs(p[k] - expect[k]));
    }
  }
  if (fc.fourcc == V4L2_PIX_FMT_MJPEG) {
    EXPECT_LE(worst, 40);
  } else {
    EXPECT_EQ(worst, 0);
  }
  src.close();
  EXPECT_EQ(emu.open_count(), 0);
  EXPECT_EQ(emu.mapping_count(), 0);
}

INSTANTIATE_TEST_SUITE_P(
    All, V4l2Formats,
    ::testing::Values(FormatCase{"yuyv", V4L2_PIX_FMT_YUYV, PixelFormat::kBgr8},
                      FormatCase{"grey", V4L2_PIX_FMT_GREY, PixelFormat::kGray8},
                      FormatCase{"rgb24", V4L2_PIX_FMT_RGB24, PixelFormat::kBgr8},
                      FormatCase{"nv12", V4L2_PIX_FMT_NV12, PixelFormat::kBgr8},
                      FormatCase{"mjpeg", V4L2_PIX_FMT_MJPEG, PixelFormat::kBgr8}),
    [](const auto& info) { return std::string(info.param.name); });

// Catches: accepting a format the device silently replaced (S_FMT adjusts instead of failing).
TEST(V4l2, UnsupportedFormatIsAClearError) {
  V4l2EmulatorOptions o;
  o.formats = {{V4L2_PIX_FMT_YUYV, 64, 48}};
  V4l2Emulator emu(o);
  V4l2Source src("cam0", 0, v4l2_config("mjpeg"), emu);
  auto s = src.open();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(s.error().message.find("MJPG"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("YUYV"), std::string::npos) << s.error().message;
  EXPECT_EQ(emu.open_count(), 0) << "fd leaked on the error path";
}

// Catches: a size the driver changed being used anyway.
TEST(V4l2, RefusedSizeIsAClearError) {
  V4l2Emulator emu;
  V4l2Source src("cam0", 0, v4l2_config("yuyv", 1920, 1080), emu);
  auto s = src.open();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("nearest: 64x48"), std::string::npos) << s.error().message;
}

// Catches: a missing device reported as anything but kNotFound with the path.
TEST(V4l2, MissingDevice) {
  V4l2Emulator emu;
  auto c = v4l2_config("yuyv");
  c.device = V4l2Options{"/dev/video7"};
  V4l2Source src("cam0", 0, c, emu);
  auto s = src.open();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kNotFound);
  EXPECT_NE(s.error().message.find("/dev/video7"), std::string::npos);
}

// Catches: exposure/gain from the YAML not reaching the device controls (units: 100 us).
TEST(V4l2, ControlsFromConfig) {
  V4l2Emulator emu;
  auto c = v4l2_config("yuyv");
  c.exposure_us = 8000;
  c.gain_db = 12;
  V4l2Source src("cam0", 0, c, emu);
  ASSERT_TRUE(src.open().ok());
  EXPECT_EQ(emu.control(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(emu.control(V4L2_CID_EXPOSURE_ABSOLUTE), 80);
  EXPECT_EQ(emu.control(V4L2_CID_AUTOGAIN), 0);
  EXPECT_EQ(emu.control(V4L2_CID_GAIN), 12);
  // Auto modes when unset.
  V4l2Emulator emu2;
  V4l2Source auto_src("cam0", 0, v4l2_config("yuyv"), emu2);
  ASSERT_TRUE(auto_src.open().ok());
  EXPECT_EQ(emu2.control(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_APERTURE_PRIORITY);
  EXPECT_EQ(emu2.control(V4L2_CID_AUTOGAIN), 1);
}

// Catches: a device lacking an exposure control while the rig sets one being ignored silently.
TEST(V4l2, RequiredControlMissing) {
  V4l2EmulatorOptions o;
  o.has_exposure = false;
  V4l2Emulator emu(o);
  auto c = v4l2_config("yuyv");
  c.exposure_us = 8000;
  V4l2Source src("cam0", 0, c, emu);
  auto s = src.open();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("exposure"), std::string::npos);
}

// Catches: calls in the wrong state reaching the device, or crashing.
TEST(V4l2, StateMachineRejectsWrongCalls) {
  V4l2Emulator emu;
  V4l2Source src("cam0", 0, v4l2_config("yuyv"), emu);
  EXPECT_EQ(src.state(), CameraState::kClosed);
  auto n = src.next(10);
  ASSERT_FALSE(n.ok());
  EXPECT_EQ(n.error().code, ErrorCode::kInternal);
  EXPECT_FALSE(src.start().ok());
  EXPECT_FALSE(src.stop().ok());
  ASSERT_TRUE(src.open().ok());
  EXPECT_FALSE(src.open().ok());
  EXPECT_EQ(src.state(), CameraState::kOpened);
  ASSERT_TRUE(src.start().ok());
  EXPECT_FALSE(src.start().ok());
  EXPECT_TRUE(emu.streaming());
  ASSERT_TRUE(src.stop().ok());
  EXPECT_FALSE(emu.streaming());
  ASSERT_TRUE(src.start().ok());  // restart after stop works
  EXPECT_TRUE(next_frame(src).ok());
  src.close();
  EXPECT_EQ(src.state(), CameraState::kClosed);
  EXPECT_EQ(emu.open_count(), 0);
}

// Catches: EAGAIN treated as an error, EIO / flagged buffers stopping the stream, corrupt JPEG
// crashing or passing as a frame, sequence gaps not counted.
TEST(V4l2, TransientFailuresAreCountedAndStreamingContinues) {
  V4l2Emulator emu;
  V4l2Source src("cam0", 0, v4l2_config("mjpeg"), emu);
  ASSERT_TRUE(src.open().ok());
  ASSERT_TRUE(src.start().ok());
  ASSERT_TRUE(next_frame(src).ok());
  int timeouts = 0, io = 0, good = 0;
  auto run = [&](int want_good) {
    good = 0;
    for (int i = 0; i < 200 && good < want_good; ++i) {
      auto f = src.next(200);
      if (f.ok()) {
        ++good;
      } else if (f.error().code == ErrorCode::kTimeout) {
        ++timeouts;
      } else {
        EXPECT_EQ(f.error().code, ErrorCode::kIo) << f.error().message;
        ++io;
      }
    }
  };
  emu.inject_eagain(1);
  emu.inject_dqbuf_eio(1);
  emu.inject_buffer_error(1);
  run(5);
  EXPECT_EQ(good, 5);
  EXPECT_GE(timeouts, 1);  // the spurious EAGAIN
  EXPECT_EQ(io, 2);        // EIO, flagged buffer
  EXPECT_EQ(src.counters().decode_errors.load(), 2u);
  emu.inject_corrupt_jpeg(1);  // separately: a flagged buffer is dropped before decoding
  run(3);
  EXPECT_EQ(io, 3);
  EXPECT_EQ(src.counters().decode_errors.load(), 3u);
  const auto drops_before = src.counters().drops.load();
  emu.inject_sequence_gap(3);
  for (int good2 = 0; good2 < 2;) {
    if (src.next(200).ok()) ++good2;
  }
  EXPECT_EQ(src.counters().drops.load() - drops_before, 3u);
  EXPECT_EQ(src.state(), CameraState::kStreaming);
}

// Catches: a vanished device (ENODEV, POLLERR) not being reported as lost.
TEST(V4l2, UnplugMidStreamIsNoticedAtOnce) {
  V4l2Emulator emu;
  V4l2Source src("cam0", 0, v4l2_config("yuyv"), emu);
  ASSERT_TRUE(src.open().ok());
  ASSERT_TRUE(src.start().ok());
  ASSERT_TRUE(next_frame(src).ok());
  emu.unplug();
  const auto t0 = std::chrono::steady_clock::now();
  auto f = src.next(1000);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code, ErrorCode::kUnavailable) << f.error().message;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  EXPECT_EQ(src.state(), CameraState::kLost);
  src.close();
  EXPECT_EQ(emu.open_count(), 0);
  EXPECT_EQ(emu.mapping_count(), 0);
  EXPECT_FALSE(src.open().ok());  // still unplugged
  emu.replug();
  EXPECT_TRUE(src.open().ok());
}

// Catches: a stalled-then-vanished device (no POLLERR) being waited on forever: the liveness
// probe after a poll timeout must notice it within one timeout.
TEST(V4l2, SilentLossIsNoticedByTheProbe) {
  V4l2Emulator emu;
  V4l2Source src("cam0", 0, v4l2_config("yuyv"), emu);
  ASSERT_TRUE(src.open().ok());
  ASSERT_TRUE(src.start().ok());
  emu.set_stalled(true);
  auto f = src.next(50);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code, ErrorCode::kTimeout);
  EXPECT_EQ(src.state(), CameraState::kStreaming);
}

// Catches: a lost camera not being reconnected by its thread, the rest of the rig stopping, or
// the status calling a camera that is being reconnected "closed" instead of lost.
TEST(V4l2, PipelineReconnectsAfterReplugWhileOtherCamerasRun) {
  V4l2Emulator emu0;
  V4l2EmulatorOptions o1;
  o1.path = "/dev/video1";
  V4l2Emulator emu1(o1);
  std::vector<std::unique_ptr<Source>> sources;
  sources.push_back(std::make_unique<V4l2Source>("cam0", 0, v4l2_config("yuyv", 64, 48, 50), emu0));
  auto c1 = v4l2_config("yuyv", 64, 48, 50);
  c1.device = V4l2Options{"/dev/video1"};
  sources.push_back(std::make_unique<V4l2Source>("cam1", 1, c1, emu1));
  SynchronizerOptions so;
  so.tolerance_ns = 30'000'000;  // two free-running sensors: up to one period apart
  so.max_wait_ns = 100'000'000;
  PipelineOptions po;
  po.wait_timeout_ms = 100;
  CapturePipeline p(std::move(sources), so, 4, cap::RingPolicy::kKeepNewest, po);
  ASSERT_TRUE(p.start().ok());
  FrameSet set;
  ASSERT_TRUE(p.pop(set, 2000));
  emu1.unplug();
  const auto t0 = std::chrono::steady_clock::now();
  while (p.camera_status()[1].state == CameraState::kStreaming &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1)) << "loss noticed late";
  // cam0 keeps capturing while cam1 is away; its frames cannot form sets.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_GT(p.camera_status()[0].counters.frames, 10u);
  // Unplugged, its re-opens fail and its source is closed between them: the status says lost.
  EXPECT_EQ(p.camera_status()[1].state, CameraState::kLost);
  emu1.replug();
  const auto t1 = std::chrono::steady_clock::now();
  while (p.camera_status()[1].counters.reconnects == 0 &&
         std::chrono::steady_clock::now() - t1 < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(p.camera_status()[1].counters.reconnects, 1u);
  EXPECT_EQ(p.camera_status()[1].state, CameraState::kStreaming);
  const auto emitted = p.synchronizer().stats().sets_emitted;
  ASSERT_TRUE(p.pop(set, 2000));
  ASSERT_TRUE(p.pop(set, 2000));
  EXPECT_GT(p.synchronizer().stats().sets_emitted, emitted);
  EXPECT_GT(p.synchronizer().stats().incomplete_sets, 0u);
  p.stop();
  EXPECT_EQ(emu0.open_count() + emu1.open_count(), 0);
}

}  // namespace
