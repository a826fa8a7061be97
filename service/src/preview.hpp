// The daemon's camera previews (rig service.preview): a downscaled JPEG of every camera, a few
// times a second, on the preview topic, for the viewer's camera tiles (docs/viewer.md).
//
//   inference worker --offer(views)--> one-slot mailbox per camera --encoder thread--> JPEG
//                                     (overwrite, counted)           (libturbojpeg) --> DDS
//
// The inference worker's cost is bounded: offer() checks a time stamp per camera, and only for a
// camera whose preview is due (at most rate_hz times a second) downscales its view into that
// camera's mailbox (cv::resize to `width` pixels: ~0.1-0.3 ms for a 960x512 view). The JPEG
// encoding and the DDS write run on the encoder's own thread. The mailbox holds one image per
// camera: an image the encoder has not taken yet is replaced by the newer one and counted in
// `overwritten`, so a slow encoder never makes the worker wait and never queues up.
//
// Thread context: create()/start()/stop()/counters() from the daemon's main thread; offer()
// from the inference worker only. Internal to the daemon (service/src).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core/mat.hpp>
#include <string>
#include <thread>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/transport/options.hpp"

namespace mvpd::transport {
class PreviewPublisher;
}

namespace mvpd::service {

struct PreviewCounters {
  std::uint64_t taken = 0;           // views downscaled into a mailbox (preview was due)
  std::uint64_t overwritten = 0;     // mailbox images replaced before the encoder took them
  std::uint64_t published = 0;       // JPEGs written to DDS
  std::uint64_t encode_errors = 0;   // libturbojpeg refused an image
  std::uint64_t publish_errors = 0;  // DDS refused a JPEG
};

class PreviewEncoder {
 public:
  // A preview writer on `transport`'s preview topic for the rig's cameras (camera i of the rig is
  // view i of offer()). Starts nothing. Errors: those of PreviewPublisher::create(), kInternal
  // when libturbojpeg cannot initialise.
  static Result<std::unique_ptr<PreviewEncoder>> create(const config::RigConfig& rig,
                                                        const transport::Options& transport);
  ~PreviewEncoder();  // stop()
  PreviewEncoder(const PreviewEncoder&) = delete;
  PreviewEncoder& operator=(const PreviewEncoder&) = delete;

  void start();
  // Wakes and joins the encoder thread (it finishes the image in hand). Idempotent.
  void stop();

  // Inference worker: offers the views of frame set `seq` (BGR or gray 8-bit, as given to the
  // model), captured at `stamp_ns`. Views of cameras not yet due are ignored. Never blocks on the
  // encoder (the mailbox lock is held only to swap two cv::Mat headers).
  void offer(std::uint64_t seq, std::int64_t stamp_ns, const std::vector<cv::Mat>& views);

  PreviewCounters counters() const;

  struct Slot;

 private:
  PreviewEncoder() = default;
  void run();

  std::string rig_name_;
  config::PreviewConfig config_;
  std::vector<std::string> cameras_;
  std::unique_ptr<transport::PreviewPublisher> publisher_;
  std::int64_t period_ns_ = 0;

  // Worker side (offer() only): when each camera's next preview is due, and the scratch image
  // that is swapped into the mailbox (the mailbox's previous image comes back for reuse).
  std::vector<std::int64_t> next_due_ns_;
  std::vector<cv::Mat> scratch_;

  std::mutex mutex_;  // guards slots_ and stopping_'s wake-up
  std::condition_variable cv_;
  std::vector<std::unique_ptr<Slot>> slots_;
  bool stopping_ = false;
  std::thread thread_;

  std::atomic<std::uint64_t> taken_{0}, overwritten_{0}, published_{0}, encode_errors_{0},
      publish_errors_{0};
};

}  // namespace mvpd::service
