// DdsSource (service/src/frame_link.hpp), a remote camera, fed by hand through its FrameChannel
// with chosen reception times: no DDS, no child processes.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>

#include "frame_link.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd_test/slowdown.hpp"

namespace {

using namespace std::chrono_literals;

mvpd::config::CameraConfig remote_camera() {
  mvpd::config::CameraConfig c;
  c.name = "cam0";
  c.source.device = mvpd::capture::DdsOptions{"capture-a", "cam0"};
  c.source.width = 4;
  c.source.height = 2;
  // fps stays the default (30): inference rigs seldom state a remote camera's rate.
  return c;
}

void deliver(mvpd::transport::FrameChannel& channel, std::uint64_t seq, std::int64_t receive_ns) {
  mvpd::transport::CameraFrame f;
  f.rig = "capture-a";
  f.camera = "cam0";
  f.seq = seq;
  f.width = 4;
  f.height = 2;
  f.stride = 12;
  f.data.assign(24, 7);
  f.host_ts_ns = f.publish_ns = receive_ns;
  channel.deliver(f, receive_ns);
}

// Streams `frames` frames arriving `interval_ns` apart (by their reception times) and pops them.
void stream(mvpd::service::DdsSource& source, mvpd::transport::FrameChannel& channel, int frames,
            std::int64_t interval_ns) {
  const std::int64_t t0 = mvpd::monotonic_ns() - frames * interval_ns;
  for (int i = 0; i < frames; ++i) {
    deliver(channel, static_cast<std::uint64_t>(i + 1), t0 + i * interval_ns);
    auto f = source.next(100);
    ASSERT_TRUE(f.ok()) << f.error().message;
  }
}

// Catches a slow remote camera (1 fps, its rate not in the inference rig) being declared lost
// each time a frame is a little late: the loss timeout follows the arrival intervals (5 of
// them), so 1.5 s without a frame is a wait, not a loss. Without that (the rig's default 30 fps:
// max(1 s, 10 periods) = 1 s) the camera was lost and re-opened every few frames under load
// (multihost.equal_raw under TSan).
TEST(DdsSource, LossTimeoutFollowsTheStreamsArrivalInterval) {
  mvpd::transport::FrameChannel channel("capture-a", "cam0", 4);
  mvpd::service::DdsSource source("cam0", 0, remote_camera(), channel);
  ASSERT_TRUE(source.open().ok());
  ASSERT_TRUE(source.start().ok());
  stream(source, channel, 5, 1'000'000'000);  // 1 fps
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < 1500ms) {
    auto f = source.next(100);
    ASSERT_FALSE(f.ok());
    ASSERT_EQ(f.error().code, mvpd::ErrorCode::kTimeout)
        << "lost after "
        << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
        << " s: " << f.error().message;
  }
  deliver(channel, 6, mvpd::monotonic_ns());
  EXPECT_TRUE(source.next(100).ok()) << "the late frame streams on";
}

// Catches the adaptive timeout making a fast camera's loss slow: at 10 fps it is still the
// rig's 1 s (between 1 and 2 s here, the next() waits included).
TEST(DdsSource, FastStreamIsLostAfterTheRigsTimeout) {
  mvpd::transport::FrameChannel channel("capture-a", "cam0", 4);
  mvpd::service::DdsSource source("cam0", 0, remote_camera(), channel);
  ASSERT_TRUE(source.open().ok());
  ASSERT_TRUE(source.start().ok());
  stream(source, channel, 10, 100'000'000);  // 10 fps
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    auto f = source.next(100);
    ASSERT_FALSE(f.ok());
    if (f.error().code == mvpd::ErrorCode::kUnavailable) break;
    ASSERT_EQ(f.error().code, mvpd::ErrorCode::kTimeout);
    ASSERT_LT(std::chrono::steady_clock::now() - t0, 3s) << "never lost";
  }
  const double lost_after =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(lost_after, 0.9);
  EXPECT_LT(lost_after, 2.0 * mvpd_test::kSlowdown);
}

}  // namespace
