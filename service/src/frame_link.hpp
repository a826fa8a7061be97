// The daemon's bridge between capture frames and the DDS frames topic (a rig split
// across hosts). capture and transport never include each other; this is where they meet.
//
//   capture node (service.role: capture):
//     capture ring --FrameSet--> InferenceWorker (no model) --FrameForwarder::forward()-->
//       JPEG (libturbojpeg) or raw --> transport::FramePublisher --> topic mvpd/frames
//   inference node (`source: {type: dds, rig, camera}` cameras):
//     transport::FrameSubscriber thread --> FrameChannel (bounded, drop-oldest) -->
//       DdsSource::do_next() on the camera thread: decode into the pool's buffer, timestamps
//       moved onto this host's clock --> Synchronizer like any camera
//
// Internal to service/. Thread context: see each class.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/capture/frame.hpp"
#include "mvpd/capture/source.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/transport/frames.hpp"
#include "turbojpeg.hpp"

namespace mvpd::service {

// A remote camera: frames of (rig, camera) from a capture node, through a FrameChannel the
// FrameSubscriber fills. Follows the Source state machine:
//   - the first open() always succeeds (the capture node may start later);
//   - next() reports the camera lost (kUnavailable) when no frame came for the loss timeout
//     (max(1 s, 10 frame periods of the rig's fps, 5 of the intervals at which this stream's
//     frames have been arriving): an inference rig seldom states a remote camera's fps, and a
//     1 fps camera is not lost each time a frame is late) or DDS reports its writer gone; the
//     pipeline then re-opens
//     it without back-off (reopen_backoff_max_ms() is 0): a re-open blocks up to kReopenWait for
//     a frame and succeeds only once frames flow again, so the camera stays degraded until the
//     capture node is back, and streams again within a frame of its return, without a restart.
// Timestamps: host_ts_ns is the capture host's stamp plus the channel's clock offset estimate
// (ClockOffsetEstimator: this host minus the capture host, minimum delay included), so the
// synchronizer compares it with local cameras' stamps. The camera thread decodes (JPEG) or
// copies (raw) into the source's own pool; the geometry is the rig camera's (source width and
// height, i.e. the calibration's): a frame of another size is refused and counted as a decode
// error.
class DdsSource final : public capture::Source {
 public:
  DdsSource(std::string name, int camera_index, const config::CameraConfig& camera,
            transport::FrameChannel& channel);
  ~DdsSource() override;

  void interrupt() override;
  int reopen_backoff_max_ms() const override { return 0; }  // do_open() waits for a frame
  // The channel's counters and estimate (any thread).
  transport::FrameChannelStats link_stats() const { return channel_.stats(); }

 protected:
  Status do_open() override;
  Status do_start() override;
  Result<capture::Frame> do_next(int timeout_ms) override;
  void do_stop() override {}
  void do_close() override;

 private:
  // How long one re-open of a lost camera waits for a frame before it reports the camera still
  // missing (the pipeline then tries again at once; the status keeps saying why).
  static constexpr std::chrono::milliseconds kReopenWait{1000};
  Status decode(const transport::CameraFrame& in, capture::Frame& out);

  config::CameraConfig camera_;
  transport::FrameChannel& channel_;
  transport::CameraFrame sample_;  // recycled through the channel
  TjHandle decompressor_;          // created on first JPEG
  // The loss timeout now: loss_timeout_ns_ or 5 arrival intervals, whichever is longer.
  std::int64_t loss_timeout_now_ns() const;

  std::int64_t loss_timeout_ns_;  // from the rig: max(1 s, 10 frame periods)
  std::int64_t last_frame_ns_ = 0;
  // Smoothed interval between frame arrivals (receive times), 0 until two frames of one start
  // came; the first frame after a (re)start is not an interval (it ends a loss).
  std::int64_t arrival_interval_ns_ = 0;
  std::int64_t last_receive_ns_ = -1;
  std::int64_t lost_at_ns_ = -1;  // monotonic_ns() when next() reported the loss; -1 = never
  std::uint64_t writers_gone_seen_ = 0;
  std::uint64_t drops_seen_ = 0;  // the channel's gaps + overflow already added to drops
};

struct ForwarderCounters {
  std::uint64_t frames = 0;          // frames handed to the publisher
  std::uint64_t encode_errors = 0;   // JPEG encoding failures (the frame is not sent)
  std::uint64_t publish_errors = 0;  // publisher refusals (timeouts included)
};

// Capture node: turns each frame of a frame set into a CameraFrame sample (JPEG at
// service.frames.jpeg_quality, or the raw pixels) and publishes it. Called by the inference
// worker's thread only (one caller); counters from any thread.
// Test hook: the environment variable MVPD_TEST_FRAME_CLOCK_OFFSET_MS (a number, test-only,
// docs/configuration.md) is added to every published host timestamp, as if the capture host's
// clock were that far ahead, so tests can check the inference node's offset estimate.
class FrameForwarder {
 public:
  // Errors: kInternal when libturbojpeg cannot be initialised; kInvalidInput for a malformed
  // MVPD_TEST_FRAME_CLOCK_OFFSET_MS.
  static Result<std::unique_ptr<FrameForwarder>> create(const config::RigConfig& rig,
                                                        transport::FramePublisher& publisher);
  ~FrameForwarder();
  FrameForwarder(const FrameForwarder&) = delete;
  FrameForwarder& operator=(const FrameForwarder&) = delete;

  // Publishes every frame of `set`. Blocking: encoding plus bounded publish waits.
  void forward(const capture::FrameSet& set);
  ForwarderCounters counters() const;

 private:
  FrameForwarder(const config::RigConfig& rig, transport::FramePublisher& publisher);

  std::string rig_name_;
  std::vector<std::string> cameras_;
  config::FramesConfig config_;
  transport::FramePublisher& publisher_;
  TjHandle compressor_;  // with encoding: jpeg
  std::vector<std::uint8_t> jpeg_;
  transport::CameraFrame sample_;
  std::int64_t test_offset_ns_ = 0;
  std::atomic<std::uint64_t> frames_{0}, encode_errors_{0}, publish_errors_{0};
};

}  // namespace mvpd::service
