#include "inference_worker.hpp"

#include <spdlog/spdlog.h>

#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

#include "frame_link.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd/base/thread_name.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/inference/pipeline.hpp"
#include "mvpd/transport/publisher.hpp"
#include "preview.hpp"

namespace mvpd::service {
namespace {

// The tracker's life states as the wire names them (0 stays "untracked").
transport::TrackState to_wire(tracking::TrackState state) {
  switch (state) {
    case tracking::TrackState::kTentative:
      return transport::TrackState::kTentative;
    case tracking::TrackState::kConfirmed:
      return transport::TrackState::kConfirmed;
    case tracking::TrackState::kCoasting:
      return transport::TrackState::kCoasting;
  }
  return transport::TrackState::kUntracked;
}

// Sets the number of persons without freeing: persons cut off the end keep their joint buffers
// in `spare` for the next frame set that needs them (a vector's resize would free them and
// allocate again when the count comes back).
void resize_persons(std::vector<transport::Person>& persons, std::size_t n,
                    std::vector<transport::Person>& spare) {
  while (persons.size() > n) {
    spare.push_back(std::move(persons.back()));
    persons.pop_back();
  }
  while (persons.size() < n) {
    if (spare.empty()) {
      persons.emplace_back();
    } else {
      persons.push_back(std::move(spare.back()));
      spare.pop_back();
    }
  }
}

}  // namespace

InferenceWorker::InferenceWorker(capture::CapturePipeline& capture, inference::Pipeline* inference,
                                 transport::PosePublisher& publisher, WorkerOptions options,
                                 std::optional<tracking::Tracker> tracker)
    : capture_(capture),
      inference_(inference),
      publisher_(publisher),
      options_(std::move(options)),
      tracker_(std::move(tracker)),
      threshold_(options_.score_threshold) {}

InferenceWorker::~InferenceWorker() {
  stop();
}

void InferenceWorker::start() {
  if (inference_) stage_.emplace(*inference_, std::move(tracker_), std::move(describer_));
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
  c.live_tracks = live_tracks_.load(std::memory_order_relaxed);
  c.tracks_created = tracks_created_.load(std::memory_order_relaxed);
  c.persons_described = persons_described_.load(std::memory_order_relaxed);
  c.appearance_refused = appearance_refused_.load(std::memory_order_relaxed);
  return c;
}

std::optional<Error> InferenceWorker::fatal_error() const {
  std::lock_guard<std::mutex> lock(fatal_mutex_);
  return fatal_error_;
}

void InferenceWorker::run() {
  set_current_thread_name("mvpd-infer");
  capture::FrameSet set;
  views_.assign(options_.views, cv::Mat());
  converted_.assign(options_.views, cv::Mat());
  frame_.rig = options_.rig_name;
  frame_.skeleton_id = inference_ && inference_->config().output_joints() == 14
                           ? transport::kSkeletonShelf14
                           : transport::kSkeletonPanoptic15;
  while (!stopping_.load()) {
    heartbeat_ns_.store(monotonic_ns());
    if (!capture_.pop(set, 200)) {
      if (capture_.ring().closed()) break;
      continue;
    }
    const std::uint64_t n = sets_in_.fetch_add(1) + 1;
    if (options_.stall_after_sets >= 0 &&
        n > static_cast<std::uint64_t>(options_.stall_after_sets)) {
      stall_until_stopped();
      break;
    }
    if (!stage_) {  // a capture node: no model
      if (forwarder_) forwarder_->forward(set);
      set.clear();
      continue;
    }
    const std::int64_t stamp = wrap_views(set);
    // Bounded: only the cameras whose preview is due are downscaled (preview.hpp).
    if (preview_) preview_->offer(n, stamp, views_);
    const Status result = stage_->infer(views_, threshold_.load());
    // The stage has described the persons: the views' buffers go back to the pool.
    for (auto& v : views_) v.release();
    set.clear();
    if (!result.ok()) {
      if (give_up_on(result.error(), set.index)) break;
      continue;
    }
    sets_inferred_.fetch_add(1);
    if (stage_->described())
      persons_described_.fetch_add(static_cast<std::uint64_t>(stage_->persons().size()),
                                   std::memory_order_relaxed);
    record_stage_times(stage_->result());
    fill_pose_frame(n, stamp);
    publish(stamp);
  }
}

// Test hook (--debug-stall-after): blocks as a hung GPU would, until stop().
void InferenceWorker::stall_until_stopped() {
  spdlog::warn("debug: inference worker stalls now (--debug-stall-after {})",
               options_.stall_after_sets);
  std::unique_lock<std::mutex> lock(stop_mutex_);
  stop_cv_.wait(lock, [this] { return stopping_.load(); });
}

// The set's frames as the model's BGR views, wrapped without a copy (gray ones converted); a
// lost camera (sync.incomplete: partial) is an absent view. Returns the mean capture time of the
// frames present (the set's own time when none is).
std::int64_t InferenceWorker::wrap_views(const capture::FrameSet& set) {
  std::int64_t stamp_sum = 0;
  std::int64_t present = 0;
  for (std::size_t i = 0; i < set.frames.size() && i < views_.size(); ++i) {
    const capture::Frame& f = set.frames[i];
    if (f.empty()) {
      views_[i].release();
      continue;
    }
    stamp_sum += f.host_ts_ns;
    ++present;
    cv::Mat wrapped(f.height, f.width, f.format == capture::PixelFormat::kGray8 ? CV_8UC1 : CV_8UC3,
                    const_cast<std::uint8_t*>(f.data()), static_cast<std::size_t>(f.stride));
    if (f.format == capture::PixelFormat::kGray8) {
      cv::cvtColor(wrapped, converted_[i], cv::COLOR_GRAY2BGR);
      views_[i] = converted_[i];
    } else {
      views_[i] = wrapped;  // no copy: the pooled buffer stays alive until set.clear()
    }
  }
  return present == 0 ? set.timestamp_ns : stamp_sum / present;
}

// A failed run: the set is dropped. Returns true when the worker must stop: a shutdown
// (kCancelled), or out of memory, which does not heal by retrying the next set (the daemon exits
// with its status; systemd may restart it with another configuration). Decided by code
// (inference's LibTorch classifier), never by text.
bool InferenceWorker::give_up_on(const Error& error, std::uint64_t set_index) {
  if (error.code == ErrorCode::kCancelled) return true;
  inference_errors_.fetch_add(1);
  if (error.code == ErrorCode::kResourceExhausted) {
    std::lock_guard<std::mutex> lock(fatal_mutex_);
    fatal_error_ = error.with_context("inference ran out of memory on " + options_.device +
                                      " (use a smaller model or another device): ");
    return true;
  }
  // One line per second at most: a persistent fault must not flood the journal.
  if (monotonic_ns() - last_error_log_ns_ > 1'000'000'000) {
    spdlog::error("inference failed on frame set {}: {}", set_index, error.message);
    last_error_log_ns_ = monotonic_ns();
  }
  return false;
}

void InferenceWorker::record_stage_times(const inference::FrameResult& r) {
  latency_.inference.record_ns(static_cast<std::int64_t>(r.timing.total_ms * 1e6));
  latency_.preprocess.record_ns(static_cast<std::int64_t>(r.timing.preprocess_ms * 1e6));
  latency_.backbone.record_ns(static_cast<std::int64_t>(r.timing.backbone_ms * 1e6));
  latency_.decoder.record_ns(static_cast<std::int64_t>(r.timing.decoder_ms * 1e6));
}

// The pose frame of this set (metres): the tracker's tracks (ids >= 1, smoothed joints) when the
// stage tracks, else the network's persons as they come, id 0 (tracking off, or a joint count the
// daemon did not let through).
void InferenceWorker::fill_pose_frame(std::uint64_t seq, std::int64_t stamp) {
  frame_.seq = seq;
  frame_.stamp_ns = stamp;
  frame_.publish_ns = 0;
  // The frame set's capture time, as published: the filters' time steps come from it.
  if (const std::vector<tracking::TrackedPerson>* tracks = stage_->track(stamp)) {
    const tracking::Tracker& tracker = stage_->tracker();
    live_tracks_.store(tracker.live_tracks(), std::memory_order_relaxed);
    tracks_created_.store(tracker.stats().tracks_created, std::memory_order_relaxed);
    appearance_refused_.store(tracker.stats().appearance_refused, std::memory_order_relaxed);
    resize_persons(frame_.persons, tracks->size(), spare_persons_);
    for (std::size_t t = 0; t < tracks->size(); ++t) {
      const tracking::TrackedPerson& src = (*tracks)[t];
      auto& dst = frame_.persons[t];
      dst.score = src.score;
      dst.id = src.id;
      dst.state = to_wire(src.state);
      dst.age_s = static_cast<float>(src.age_s);
      dst.joints.resize(src.joints_mm.size());
      for (std::size_t j = 0; j < src.joints_mm.size(); ++j) {
        dst.joints[j].x = src.joints_mm[j].x / 1000.0f;
        dst.joints[j].y = src.joints_mm[j].y / 1000.0f;
        dst.joints[j].z = src.joints_mm[j].z / 1000.0f;
        dst.joints[j].confidence = src.joint_confidence[j];
      }
    }
    return;
  }
  const inference::PoseBatch& persons = stage_->persons();
  const int joints = persons.joints_per_person();
  const std::size_t count = static_cast<std::size_t>(persons.size());
  resize_persons(frame_.persons, count, spare_persons_);
  for (std::size_t p = 0; p < count; ++p) {
    const float* xyz = persons.joints_mm(static_cast<int>(p));
    const float* confidence = persons.joint_scores(static_cast<int>(p));
    auto& dst = frame_.persons[p];
    dst.score = persons.score(static_cast<int>(p));
    dst.id = 0;
    dst.state = transport::TrackState::kUntracked;
    dst.age_s = 0.0f;
    dst.joints.resize(static_cast<std::size_t>(joints));
    for (int j = 0; j < joints; ++j) {
      dst.joints[j].x = xyz[3 * j] / 1000.0f;
      dst.joints[j].y = xyz[3 * j + 1] / 1000.0f;
      dst.joints[j].z = xyz[3 * j + 2] / 1000.0f;
      dst.joints[j].confidence = confidence[j];
    }
  }
}

void InferenceWorker::publish(std::int64_t stamp) {
  if (auto s = publisher_.publish(frame_); !s.ok()) {
    publish_errors_.fetch_add(1);
    spdlog::debug("publish failed: {}", s.error().message);
    return;
  }
  frames_published_.fetch_add(1);
  latency_.end_to_end.record_ns(monotonic_ns() - stamp);
}

}  // namespace mvpd::service
