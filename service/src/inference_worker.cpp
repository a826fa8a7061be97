#include "inference_worker.hpp"

#include <spdlog/spdlog.h>

#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

#include "mvpd/base/clock.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/inference/pipeline.hpp"
#include "mvpd/transport/publisher.hpp"

namespace mvpd::service {

InferenceWorker::InferenceWorker(capture::CapturePipeline& capture, inference::Pipeline* inference,
                                 transport::PosePublisher& publisher, WorkerOptions options)
    : capture_(capture),
      inference_(inference),
      publisher_(publisher),
      options_(std::move(options)),
      threshold_(options_.score_threshold) {}

InferenceWorker::~InferenceWorker() {
  stop();
}

void InferenceWorker::start() {
  heartbeat_ns_.store(monotonic_ns());
  thread_ = std::thread([this] { run(); });
}

void InferenceWorker::stop() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stopping_.store(true);
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

WorkerCounters InferenceWorker::counters() const {
  WorkerCounters c;
  c.sets_in = sets_in_.load(std::memory_order_relaxed);
  c.sets_inferred = sets_inferred_.load(std::memory_order_relaxed);
  c.inference_errors = inference_errors_.load(std::memory_order_relaxed);
  c.frames_published = frames_published_.load(std::memory_order_relaxed);
  c.publish_errors = publish_errors_.load(std::memory_order_relaxed);
  return c;
}

std::optional<Error> InferenceWorker::fatal_error() const {
  std::lock_guard<std::mutex> lock(fatal_mutex_);
  return fatal_error_;
}

void InferenceWorker::run() {
  capture::FrameSet set;
  std::vector<cv::Mat> views(options_.views);
  std::vector<cv::Mat> converted(options_.views);  // gray -> BGR, reused across sets
  transport::PoseFrame frame;
  inference::FrameResult inferred;  // poses and stage times, buffers reused across sets
  frame.rig = options_.rig_name;
  frame.skeleton_id = inference_ && inference_->config().output_joints() == 14
                          ? transport::kSkeletonShelf14
                          : transport::kSkeletonPanoptic15;
  std::int64_t last_error_log_ns = 0;
  while (!stopping_.load()) {
    heartbeat_ns_.store(monotonic_ns());
    if (!capture_.pop(set, 200)) {
      if (capture_.ring().closed()) break;
      continue;
    }
    const std::uint64_t n = sets_in_.fetch_add(1) + 1;
    if (options_.stall_after_sets >= 0 &&
        n > static_cast<std::uint64_t>(options_.stall_after_sets)) {
      spdlog::warn("debug: inference worker stalls now (--debug-stall-after {})",
                   options_.stall_after_sets);
      std::unique_lock<std::mutex> lock(stop_mutex_);
      stop_cv_.wait(lock, [this] { return stopping_.load(); });
      break;
    }
    if (!inference_) {
      set.clear();
      continue;
    }
    std::int64_t stamp_sum = 0;
    for (std::size_t i = 0; i < set.frames.size() && i < views.size(); ++i) {
      const capture::Frame& f = set.frames[i];
      stamp_sum += f.host_ts_ns;
      cv::Mat wrapped(f.height, f.width,
                      f.format == capture::PixelFormat::kGray8 ? CV_8UC1 : CV_8UC3,
                      const_cast<std::uint8_t*>(f.data()), static_cast<std::size_t>(f.stride));
      if (f.format == capture::PixelFormat::kGray8) {
        cv::cvtColor(wrapped, converted[i], cv::COLOR_GRAY2BGR);
        views[i] = converted[i];
      } else {
        views[i] = wrapped;  // no copy: the pooled buffer stays alive until set.clear()
      }
    }
    const std::int64_t stamp = set.frames.empty()
                                   ? set.timestamp_ns
                                   : stamp_sum / static_cast<std::int64_t>(set.frames.size());
    Status result = inference_->run(views, threshold_.load(), inferred);
    for (auto& v : views) v.release();
    set.clear();
    if (!result.ok() && result.error().code == ErrorCode::kCancelled) break;
    if (!result.ok()) {
      inference_errors_.fetch_add(1);
      const Error& error = result.error();
      // Out of memory does not heal by retrying the next set: give up and let the daemon exit
      // (systemd may restart it with another configuration). Decided by code (inference's
      // LibTorch classifier), never by text.
      if (error.code == ErrorCode::kResourceExhausted) {
        std::lock_guard<std::mutex> lock(fatal_mutex_);
        fatal_error_ = error.with_context("inference ran out of memory on " + options_.device +
                                          " (use a smaller model or another device): ");
        break;
      }
      // One line per second at most: a persistent fault must not flood the journal.
      if (monotonic_ns() - last_error_log_ns > 1'000'000'000) {
        spdlog::error("inference failed on frame set {}: {}", set.index, error.message);
        last_error_log_ns = monotonic_ns();
      }
      continue;
    }
    sets_inferred_.fetch_add(1);
    const inference::FrameResult& r = inferred;
    latency_.inference.record_ns(static_cast<std::int64_t>(r.timing.total_ms * 1e6));
    latency_.preprocess.record_ns(static_cast<std::int64_t>(r.timing.preprocess_ms * 1e6));
    latency_.backbone.record_ns(static_cast<std::int64_t>(r.timing.backbone_ms * 1e6));
    latency_.decoder.record_ns(static_cast<std::int64_t>(r.timing.decoder_ms * 1e6));

    frame.seq = n;
    frame.stamp_ns = stamp;
    frame.publish_ns = 0;
    const int joints = r.persons.joints_per_person();
    frame.persons.resize(static_cast<std::size_t>(r.persons.size()));
    for (int p = 0; p < r.persons.size(); ++p) {
      const float* xyz = r.persons.joints_mm(p);
      const float* confidence = r.persons.joint_scores(p);
      auto& dst = frame.persons[static_cast<std::size_t>(p)];
      dst.score = r.persons.score(p);
      dst.id = 0;
      dst.joints.resize(static_cast<std::size_t>(joints));
      for (int j = 0; j < joints; ++j) {
        dst.joints[j].x = xyz[3 * j] / 1000.0f;
        dst.joints[j].y = xyz[3 * j + 1] / 1000.0f;
        dst.joints[j].z = xyz[3 * j + 2] / 1000.0f;
        dst.joints[j].confidence = confidence[j];
      }
    }
    if (auto s = publisher_.publish(frame); !s.ok()) {
      publish_errors_.fetch_add(1);
      spdlog::debug("publish failed: {}", s.error().message);
      continue;
    }
    frames_published_.fetch_add(1);
    latency_.end_to_end.record_ns(monotonic_ns() - stamp);
  }
}

}  // namespace mvpd::service
