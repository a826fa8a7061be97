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

// The tracker reads the pose batch's flat x, y, z floats as its Joint3 records in place.
static_assert(sizeof(tracking::Joint3) == 3 * sizeof(float) &&
                  alignof(tracking::Joint3) == alignof(float),
              "tracking::Joint3 must be three packed floats");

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
      if (forwarder_) forwarder_->forward(set);
      set.clear();
      continue;
    }
    std::int64_t stamp_sum = 0;
    std::int64_t present = 0;
    for (std::size_t i = 0; i < set.frames.size() && i < views.size(); ++i) {
      const capture::Frame& f = set.frames[i];
      if (f.empty()) {
        views[i].release();  // a lost camera (sync.incomplete: partial): an absent view
        continue;
      }
      stamp_sum += f.host_ts_ns;
      ++present;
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
    const std::int64_t stamp = present == 0 ? set.timestamp_ns : stamp_sum / present;
    // Bounded: only the cameras whose preview is due are downscaled (preview.hpp).
    if (preview_) preview_->offer(n, stamp, views);
    Status result = inference_->run(views, threshold_.load(), inferred);
    // The descriptors are sampled from the views before their buffers go back to the pool.
    const bool described = result.ok() && describer_ && tracker_ &&
                           inferred.persons.joints_per_person() == tracker_->options().num_joints;
    if (described) {
      const bool any = !inferred.persons.empty();
      describer_->describe(views, any ? inferred.persons.joints_mm(0) : nullptr,
                           any ? inferred.persons.joint_scores(0) : nullptr,
                           static_cast<std::size_t>(inferred.persons.size()), descriptors_);
      persons_described_.fetch_add(static_cast<std::uint64_t>(inferred.persons.size()),
                                   std::memory_order_relaxed);
    }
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
    const std::size_t count = static_cast<std::size_t>(r.persons.size());
    if (tracker_ && joints == tracker_->options().num_joints) {
      // The tracker reads the batch's flat arrays in place; only the scores are gathered.
      track_scores_.resize(count);
      for (std::size_t p = 0; p < count; ++p)
        track_scores_[p] = r.persons.score(static_cast<int>(p));
      tracking::DetectionBatch batch;
      batch.persons = count;
      if (count > 0) {
        batch.scores = track_scores_.data();
        batch.joints_mm = reinterpret_cast<const tracking::Joint3*>(r.persons.joints_mm(0));
        batch.joint_confidence = r.persons.joint_scores(0);
        if (described) {
          batch.appearance = descriptors_.data();
          batch.appearance_dims = static_cast<std::size_t>(describer_->dims());
        }
      }
      // The frame set's capture time, as published: the filters' time steps come from it.
      const std::vector<tracking::TrackedPerson>& tracks = tracker_->update(batch, stamp);
      live_tracks_.store(tracker_->live_tracks(), std::memory_order_relaxed);
      tracks_created_.store(tracker_->stats().tracks_created, std::memory_order_relaxed);
      appearance_refused_.store(tracker_->stats().appearance_refused, std::memory_order_relaxed);
      resize_persons(frame.persons, tracks.size(), spare_persons_);
      for (std::size_t t = 0; t < tracks.size(); ++t) {
        const tracking::TrackedPerson& src = tracks[t];
        auto& dst = frame.persons[t];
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
    } else {
      // Untracked (tracking off, or a joint count the daemon did not let through): the
      // network's persons as they come, id 0.
      resize_persons(frame.persons, count, spare_persons_);
      for (std::size_t p = 0; p < count; ++p) {
        const float* xyz = r.persons.joints_mm(static_cast<int>(p));
        const float* confidence = r.persons.joint_scores(static_cast<int>(p));
        auto& dst = frame.persons[p];
        dst.score = r.persons.score(static_cast<int>(p));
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
