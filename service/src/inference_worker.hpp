// The inference worker: one owned thread that pops frame sets from the capture ring, runs the
// frame stage on their views (mvpd::stage: the model, the describer, the tracker), converts the
// result to a pose frame and publishes it, counting each step. Internal to the daemon
// (service/src); it is the only code that sees capture, the frame stage and transport at once,
// per frame.
//
// Thread context: start()/stop()/counters()/fatal_error() from the daemon's main thread; the
// worker thread runs run() and is the only user of the tracker it owns. The borrowed parts
// (capture, inference, publisher) must outlive it.
// Allocation: once its buffers have grown to the largest scene seen, a frame set costs no heap
// allocation in the worker's own code (pose frame, tracker input and output are reused).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "mvpd/appearance/describer.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/service/latency.hpp"
#include "mvpd/stage/frame_stage.hpp"
#include "mvpd/tracking/tracker.hpp"
#include "mvpd/transport/types.hpp"

namespace mvpd::capture {
class CapturePipeline;
struct FrameSet;
}  // namespace mvpd::capture
namespace mvpd::inference {
class Pipeline;
}
namespace mvpd::transport {
class PosePublisher;
}

namespace mvpd::service {

class PreviewEncoder;
class FrameForwarder;

struct WorkerOptions {
  std::string rig_name;
  std::string device;  // the inference device, for messages
  std::size_t views = 0;
  double score_threshold = 0.1;
  // Test hook (mvpd --debug-stall-after N): after N frame sets the worker blocks until stop(),
  // as a hung GPU would, so tests can see the watchdog pings stop. -1: off.
  long stall_after_sets = -1;
};

// Monotonic counters, read at any time (relaxed atomics: each is exact, a snapshot of several is
// not atomic as a whole, which the health line tolerates).
struct WorkerCounters {
  std::uint64_t sets_in = 0;           // frame sets popped from the ring
  std::uint64_t sets_inferred = 0;     // frame sets the model ran on
  std::uint64_t inference_errors = 0;  // runs that failed (the set is dropped)
  std::uint64_t frames_published = 0;  // pose frames written
  std::uint64_t publish_errors = 0;    // pose frames the publisher refused
  // Tracking (zero when it is off). live_tracks is a gauge: the tracker's live tracks
  // (tentative, confirmed, coasting, hidden) after the last frame set.
  std::uint64_t live_tracks = 0;
  std::uint64_t tracks_created = 0;  // ids handed out so far (the last id)
  // Appearance cue (zero when it is off): persons described from the views, and
  // detection-track pairs its gate kept apart (TrackerStats::appearance_refused).
  std::uint64_t persons_described = 0;
  std::uint64_t appearance_refused = 0;
};

struct WorkerLatency {
  LatencyHistogram inference, preprocess, backbone, decoder;
  LatencyHistogram end_to_end;  // capture time -> published
};

class InferenceWorker {
 public:
  // `inference` may be null (a rig without an inference section): sets are popped and dropped.
  // `tracker` (rig.tracking.enabled): fed with every successful run's persons and the frame
  // set's capture time; its tracks (ids >= 1, smoothed joints, combined joint confidence) are
  // published instead of the raw persons. Its num_joints must be the model's output joints (the
  // daemon checks). nullopt: the raw persons are published with id 0.
  InferenceWorker(capture::CapturePipeline& capture, inference::Pipeline* inference,
                  transport::PosePublisher& publisher, WorkerOptions options,
                  std::optional<tracking::Tracker> tracker = std::nullopt);
  ~InferenceWorker();  // stop()
  InferenceWorker(const InferenceWorker&) = delete;
  InferenceWorker& operator=(const InferenceWorker&) = delete;

  // Camera previews (rig service.preview): each frame set's views are offered to `preview`
  // (borrowed; it must outlive the worker) before the model runs. Call before start().
  void set_preview(PreviewEncoder* preview) { preview_ = preview; }
  // Capture node (service.role: capture, no model): every popped frame set is handed to
  // `forwarder` (borrowed; it must outlive the worker), which publishes its frames. Call before
  // start().
  void set_forwarder(FrameForwarder* forwarder) { forwarder_ = forwarder; }
  // Appearance cue (rig tracking.appearance.enabled): each run's persons are described from the
  // frame set's views (the tracker's bones, the rig's cameras) and the tracker reads the
  // descriptors. Call before start(); only with a tracker.
  void set_describer(appearance::Describer describer) { describer_.emplace(std::move(describer)); }

  void start();
  // Asks the thread to finish and joins it. It returns within one pop timeout (200 ms) plus the
  // set in flight; the daemon also sets the inference pipeline's cancel flag first, so a forward
  // pass is abandoned between stages. Idempotent.
  void stop();

  // Live, thread-safe.
  void set_score_threshold(double threshold) { threshold_.store(threshold); }
  WorkerCounters counters() const;
  const WorkerLatency& latency() const { return latency_; }
  std::int64_t heartbeat_ns() const { return heartbeat_ns_.load(); }
  // An error after which the worker gave up (inference out of memory: kResourceExhausted); the
  // daemon stops and exits with its code's status. nullopt while running normally.
  std::optional<Error> fatal_error() const;

 private:
  // The worker thread's loop and its steps, in order.
  void run();
  void stall_until_stopped();
  std::int64_t wrap_views(const capture::FrameSet& set);         // -> the set's capture time
  bool give_up_on(const Error& error, std::uint64_t set_index);  // true: leave the loop
  void record_stage_times(const inference::FrameResult& r);
  void fill_pose_frame(std::uint64_t seq, std::int64_t stamp);
  void publish(std::int64_t stamp);

  capture::CapturePipeline& capture_;
  inference::Pipeline* inference_;
  transport::PosePublisher& publisher_;
  PreviewEncoder* preview_ = nullptr;
  FrameForwarder* forwarder_ = nullptr;
  WorkerOptions options_;
  // Until start(); then the frame stage owns them (null inference: no stage).
  std::optional<tracking::Tracker> tracker_;
  std::optional<appearance::Describer> describer_;
  std::optional<stage::FrameStage> stage_;  // worker thread only, once started
  // Worker thread only, reused across frame sets: the views (gray cameras converted to BGR),
  // the pose frame and the persons shrunk off it (their joint buffers kept).
  std::vector<cv::Mat> views_, converted_;
  transport::PoseFrame frame_;
  std::vector<transport::Person> spare_persons_;
  std::int64_t last_error_log_ns_ = 0;
  std::thread thread_;

  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::atomic<bool> stopping_{false};

  std::atomic<double> threshold_;
  std::atomic<std::int64_t> heartbeat_ns_{0};
  std::atomic<std::uint64_t> sets_in_{0}, sets_inferred_{0}, inference_errors_{0},
      frames_published_{0}, publish_errors_{0}, live_tracks_{0}, tracks_created_{0},
      persons_described_{0}, appearance_refused_{0};
  WorkerLatency latency_;

  mutable std::mutex fatal_mutex_;
  std::optional<Error> fatal_error_;
};

}  // namespace mvpd::service
