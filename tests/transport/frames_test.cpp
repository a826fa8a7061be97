// The frames topic (transport/frames.hpp): FramePublisher -> DDS -> FrameSubscriber -> channels,
// the channel's bounded queue and counters, and the clock offset estimator.
#include <gtest/gtest.h>

#include <chrono>
#include <numeric>
#include <thread>

#include "child.hpp"
#include "mvpd/transport/frames.hpp"

namespace tp = mvpd::transport;
using namespace std::chrono_literals;

namespace {

tp::CameraFrame raw_frame(const std::string& rig, const std::string& camera, std::uint64_t seq,
                          int width, int height) {
  tp::CameraFrame f;
  f.rig = rig;
  f.camera = camera;
  f.seq = seq;
  f.trigger_index = static_cast<std::int64_t>(seq) + 1000;
  f.device_ts_ns = 77;
  f.host_ts_ns = mvpd::monotonic_ns();
  f.width = static_cast<std::uint32_t>(width);
  f.height = static_cast<std::uint32_t>(height);
  f.stride = static_cast<std::uint32_t>(width * 3);
  f.format = tp::FramePixelFormat::kBgr8;
  f.encoding = tp::FrameEncoding::kRaw;
  f.data.resize(f.stride * f.height);
  for (std::size_t i = 0; i < f.data.size(); ++i)
    f.data[i] = static_cast<std::uint8_t>((i * 7 + seq) & 0xff);
  return f;
}

// Catches a wrong sign, a mean instead of a minimum (the delays are all positive) and an
// estimator that never forgets (clocks drift, so old minima must leave the window).
TEST(ClockOffsetEstimator, TakesTheWindowedMinimumOfTheDelay) {
  tp::ClockOffsetEstimator e(1000);
  EXPECT_FALSE(e.valid());
  // Remote clock 500 behind: receive = send + 500 + delay (delay 3..40).
  e.add(0, 540);
  e.add(100, 603);
  e.add(200, 720);
  EXPECT_TRUE(e.valid());
  EXPECT_EQ(e.offset_ns(), 503);
  // Two windows later the early minimum is gone.
  e.add(1200, 1720);  // new block
  e.add(2400, 2920);  // another: the 503 block is dropped
  EXPECT_EQ(e.offset_ns(), 520);
}

// A lost remote camera's re-open waits on its channel for the next frame (DdsSource::do_open).
// Catches a wait that is not woken by the delivery (the camera would come back only when the
// wait times out), one that consumes the frame it waited for, and one that ignores interrupt()
// (a stopping daemon would hang in it).
TEST(FrameChannel, WaitForFrameWakesOnDeliveryAndOnInterrupt) {
  tp::FrameChannel channel("capW", "cam0", 2);
  EXPECT_FALSE(channel.wait_for_frame(10ms)) << "empty: times out";
  auto started = std::chrono::steady_clock::now();
  std::thread deliverer([&] {
    std::this_thread::sleep_for(50ms);
    tp::CameraFrame f = raw_frame("capW", "cam0", 1, 4, 2);
    channel.deliver(f, mvpd::monotonic_ns());
  });
  EXPECT_TRUE(channel.wait_for_frame(20s));
  EXPECT_LT(std::chrono::steady_clock::now() - started, 10s) << "not woken by the delivery";
  deliverer.join();
  tp::CameraFrame got;
  ASSERT_TRUE(channel.pop(got, 0ms)) << "the frame waited for stays queued";
  EXPECT_EQ(got.seq, 1u);

  started = std::chrono::steady_clock::now();
  std::thread interrupter([&] {
    std::this_thread::sleep_for(50ms);
    channel.interrupt();
  });
  EXPECT_FALSE(channel.wait_for_frame(20s));
  EXPECT_LT(std::chrono::steady_clock::now() - started, 10s) << "not woken by interrupt()";
  interrupter.join();
  EXPECT_FALSE(channel.wait_for_frame(10ms)) << "the interrupt was consumed: this one times out";
}

// A capture node that takes 300 ms from capture to write (a slow JPEG encoder, a loaded host, a
// sanitizer build) must not read as a clock 300 ms off: the estimate pairs the write time with
// the receive time, not the capture time. Catches the capture stamp used as the send time (the
// remote frames would then be placed 300 ms late and never sync with local cameras).
TEST(FrameTopic, ClockOffsetLeavesOutTheTimeBeforeTheWrite) {
  auto o = mvpd_test::loopback_options(mvpd_test::unique_topic("late_poses"), 0);
  o.frames_topic = mvpd_test::unique_topic("late_frames");
  auto sub = tp::FrameSubscriber::create(o);
  ASSERT_TRUE(sub.ok()) << sub.error().message;
  auto channel = (*sub)->add_camera("capL", "cam0", 4);
  ASSERT_TRUE(channel.ok());
  ASSERT_TRUE((*sub)->start().ok());
  auto pub = tp::FramePublisher::create(o, tp::this_process_identity("capL"));
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  for (int i = 0; i < 200 && (*pub)->matched_subscribers() == 0; ++i)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ((*pub)->matched_subscribers(), 1);
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    tp::CameraFrame f = raw_frame("capL", "cam0", seq, 32, 24);
    f.host_ts_ns -= 300'000'000;  // captured 300 ms ago
    const std::int64_t before = mvpd::monotonic_ns();
    ASSERT_TRUE((*pub)->publish(f).ok());
    tp::CameraFrame got;
    std::int64_t receive_ns = 0;
    ASSERT_TRUE((*channel)->pop(got, 5s, &receive_ns));
    EXPECT_EQ(got.host_ts_ns, f.host_ts_ns);
    EXPECT_GE(got.publish_ns, before) << "the write time, stamped by the publisher";
    EXPECT_LE(got.publish_ns, receive_ns);
  }
  const tp::FrameChannelStats st = (*channel)->stats();
  ASSERT_TRUE(st.clock_offset_valid);
  EXPECT_GE(st.clock_offset_ns, 0);
  EXPECT_LT(st.clock_offset_ns, 100'000'000) << "the 300 ms before the write taken for offset";
}

// A raw frame goes through DDS byte for byte with every field; frames of a camera without a
// channel are counted as ignored, not delivered; the channel keeps `depth` frames, dropping the
// oldest and counting it, and counts sequence gaps. Catches field mix-ups in the conversion, a
// queue that grows without bound, or frames delivered to the wrong camera.
TEST(FrameTopic, RawFramesArriveExactlyAndUnlistedCamerasAreIgnored) {
  auto o = mvpd_test::loopback_options(mvpd_test::unique_topic("frames-poses"), 0);
  o.frames_topic = mvpd_test::unique_topic("frames");
  auto sub = tp::FrameSubscriber::create(o);
  ASSERT_TRUE(sub.ok()) << sub.error().message;
  auto channel = (*sub)->add_camera("capA", "cam0", 2);
  ASSERT_TRUE(channel.ok());
  EXPECT_FALSE((*sub)->add_camera("capA", "cam0").ok()) << "a pair registered twice";
  ASSERT_TRUE((*sub)->start().ok());
  tp::WriterIdentity id = tp::this_process_identity("capA");
  auto pub = tp::FramePublisher::create(o, id);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  for (int i = 0; i < 200 && (*pub)->matched_subscribers() == 0; ++i)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ((*pub)->matched_subscribers(), 1);

  const tp::CameraFrame sent = raw_frame("capA", "cam0", 5, 64, 48);
  ASSERT_TRUE((*pub)->publish(sent).ok());
  tp::CameraFrame got;
  std::int64_t receive_ns = 0;
  ASSERT_TRUE((*channel)->pop(got, 5s, &receive_ns));
  EXPECT_EQ(got.rig, "capA");
  EXPECT_EQ(got.camera, "cam0");
  EXPECT_EQ(got.seq, 5u);
  EXPECT_EQ(got.trigger_index, 1005);
  EXPECT_EQ(got.device_ts_ns, 77);
  EXPECT_EQ(got.host_ts_ns, sent.host_ts_ns);
  EXPECT_EQ(got.width, 64u);
  EXPECT_EQ(got.height, 48u);
  EXPECT_EQ(got.stride, 192u);
  EXPECT_EQ(got.format, tp::FramePixelFormat::kBgr8);
  EXPECT_EQ(got.encoding, tp::FrameEncoding::kRaw);
  EXPECT_EQ(got.writer_pid, id.pid);
  EXPECT_EQ(got.writer_host, id.host);
  EXPECT_EQ(got.writer_start_ns, id.start_unix_ns);
  EXPECT_TRUE(got.data == sent.data) << "pixels changed on the way";
  EXPECT_GE(receive_ns, sent.host_ts_ns);

  // Unlisted camera (same rig) and unlisted rig (same camera name): ignored.
  ASSERT_TRUE((*pub)->publish(raw_frame("capA", "cam9", 1, 8, 8)).ok());
  ASSERT_TRUE((*pub)->publish(raw_frame("capB", "cam0", 1, 8, 8)).ok());
  for (int i = 0; i < 500 && (*sub)->ignored() < 2; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ((*sub)->ignored(), 2u);
  EXPECT_FALSE((*channel)->pop(got, 100ms)) << "an unlisted camera's frame was delivered";

  // Seq 6, 7, 9, 10 without popping: the queue of 2 keeps 9 and 10, 2 dropped, 1 gap (8).
  for (std::uint64_t seq : {6u, 7u, 9u, 10u}) {
    ASSERT_TRUE((*pub)->publish(raw_frame("capA", "cam0", seq, 64, 48)).ok());
    std::this_thread::sleep_for(50ms);  // each reaches the channel before the next is sent
  }
  for (int i = 0; i < 500 && (*channel)->stats().received < 5; ++i)
    std::this_thread::sleep_for(10ms);
  const tp::FrameChannelStats st = (*channel)->stats();
  EXPECT_EQ(st.received, 5u);
  EXPECT_EQ(st.overflow, 2u);
  EXPECT_EQ(st.seq_gaps, 1u);
  EXPECT_TRUE(st.writer_alive);
  EXPECT_TRUE(st.clock_offset_valid);
  EXPECT_GE(st.clock_offset_ns, 0) << "one host: the offset is the (positive) delay";
  EXPECT_LT(st.clock_offset_ns, 1'000'000'000);
  ASSERT_TRUE((*channel)->pop(got, 1s));
  EXPECT_EQ(got.seq, 9u);
  ASSERT_TRUE((*channel)->pop(got, 1s));
  EXPECT_EQ(got.seq, 10u);
  EXPECT_EQ((*pub)->counters().published, 7u);

  // The writer goes away: the channel hears of it from DDS.
  pub->reset();
  for (int i = 0; i < 500 && (*channel)->stats().writer_alive; ++i)
    std::this_thread::sleep_for(10ms);
  EXPECT_FALSE((*channel)->stats().writer_alive);
  EXPECT_EQ((*channel)->stats().writers_gone, 1u);
}

}  // namespace
