#include "mvpd/service/daemon.hpp"

#include <spdlog/spdlog.h>

#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

#include "inference_setup.hpp"
#include "mvpd/base/log.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/service/transport_options.hpp"
#include "mvpd/transport/publisher.hpp"

namespace mvpd::service {
namespace {

std::int64_t now_ns() {
  return mvpd::monotonic_ns();
}

const char* state_name(capture::CameraState s) {
  switch (s) {
    case capture::CameraState::kClosed:
      return "closed";
    case capture::CameraState::kOpened:
      return "opened";
    case capture::CameraState::kStreaming:
      return "streaming";
    case capture::CameraState::kLost:
      return "lost";
  }
  return "?";
}

}  // namespace

Daemon::Daemon(const config::RigConfig& rig, const DaemonOptions& options)
    : rig_(rig), options_(options) {
  threshold_.store(rig.inference.score_threshold);
  last_camera_frames_.assign(rig.cameras.size(), 0);
}

Daemon::~Daemon() {
  stop();
}

Result<std::unique_ptr<Daemon>> Daemon::create(const config::RigConfig& rig,
                                               const DaemonOptions& options) {
  std::unique_ptr<Daemon> d(new Daemon(rig, options));
  MVPD_ASSIGN_OR_RETURN(d->capture_, capture::CapturePipeline::create(rig));
  if (rig.inference.enabled) {
    spdlog::info("loading model {} on {}", rig.inference.checkpoint, rig.inference.device);
    // A shutdown drops the set in flight between stages instead of finishing it.
    MVPD_ASSIGN_OR_RETURN(d->inference_, make_inference_pipeline(rig, &d->stopping_));
  }
  MVPD_ASSIGN_OR_RETURN(d->publisher_,
                        transport::PosePublisher::create(to_transport_options(rig.transport)));
  return d;
}

Status Daemon::start() {
  if (started_) return make_error(ErrorCode::kInternal, "the daemon was already started");
  started_ = true;
  const bool shelf = inference_ && inference_->config().output_joints() == 14;
  MVPD_TRY(publisher_->publish_skeleton(shelf ? transport::shelf14_skeleton(rig_.name)
                                              : transport::panoptic15_skeleton(rig_.name)));
  MVPD_TRY(capture_->start());
  heartbeat_ns_.store(now_ns());
  last_metrics_ns_ = now_ns();
  worker_ = std::thread([this] { run_worker(); });
  return {};
}

void Daemon::stop() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    if (stopping_.exchange(true)) {
      // Second caller (destructor after an explicit stop): the threads are already joined.
      if (!worker_.joinable()) return;
    }
  }
  stop_cv_.notify_all();
  // Closing the ring wakes the worker's pop(); the cameras stop within one frame wait.
  if (capture_) capture_->stop();
  if (worker_.joinable()) worker_.join();
}

void Daemon::run_worker() {
  capture::FrameSet set;
  std::vector<cv::Mat> views(rig_.cameras.size());
  std::vector<cv::Mat> converted(rig_.cameras.size());  // gray -> BGR, reused across sets
  transport::PoseFrame frame;
  inference::FrameResult inferred;  // poses and stage times, buffers reused across sets
  frame.rig = rig_.name;
  frame.skeleton_id = inference_ && inference_->config().output_joints() == 14
                          ? transport::kSkeletonShelf14
                          : transport::kSkeletonPanoptic15;
  std::int64_t last_error_log_ns = 0;
  while (!stopping_.load()) {
    heartbeat_ns_.store(now_ns());
    if (!capture_->pop(set, 200)) {
      if (capture_->ring().closed()) break;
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
      const std::string& message = result.error().message;
      // Out of memory (host or device) is classified by inference's LibTorch classifier.
      if (result.error().code == ErrorCode::kResourceExhausted) {
        std::lock_guard<std::mutex> lock(fatal_mutex_);
        fatal_error_ = "inference ran out of memory on " + rig_.inference.device + ": " + message +
                       " (use a smaller model or another device)";
        break;
      }
      // One line per second at most: a persistent fault must not flood the journal.
      if (now_ns() - last_error_log_ns > 1'000'000'000) {
        spdlog::error("inference failed on frame set {}: {}", set.index, message);
        last_error_log_ns = now_ns();
      }
      continue;
    }
    sets_inferred_.fetch_add(1);
    const inference::FrameResult& r = inferred;
    inference_latency_.record_ns(static_cast<std::int64_t>(r.timing.total_ms * 1e6));
    preprocess_latency_.record_ns(static_cast<std::int64_t>(r.timing.preprocess_ms * 1e6));
    backbone_latency_.record_ns(static_cast<std::int64_t>(r.timing.backbone_ms * 1e6));
    decoder_latency_.record_ns(static_cast<std::int64_t>(r.timing.decoder_ms * 1e6));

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
    if (auto s = publisher_->publish(frame); !s.ok()) {
      publish_errors_.fetch_add(1);
      spdlog::debug("publish failed: {}", s.error().message);
      continue;
    }
    frames_published_.fetch_add(1);
    end_to_end_latency_.record_ns(mvpd::monotonic_ns() - stamp);
  }
}

Health Daemon::health() const {
  Health h;
  const std::int64_t now = now_ns();
  h.worker_alive = stopping_.load() || (now - heartbeat_ns_.load()) <
                                           static_cast<std::int64_t>(rig_.service.watchdog_s * 1e9);
  h.frames_flowing = inference_ ? frames_published_.load() > 0 : sets_in_.load() > 0;
  std::string lost;
  int streaming = 0;
  for (const auto& c : capture_->camera_status()) {
    if (c.state == capture::CameraState::kStreaming) {
      ++streaming;
    } else {
      lost += (lost.empty() ? "" : ", ") + c.name + " " + state_name(c.state) +
              (c.last_error.empty() ? "" : " (" + c.last_error + ")");
    }
  }
  if (stopping_.load()) {
    h.state = "stopping";
  } else if (!lost.empty()) {
    h.state = "degraded";
  } else if (!h.frames_flowing) {
    h.state = "starting";
  } else {
    h.state = "running";
  }
  char line[512];
  const auto lat = inference_latency_.summary();
  std::snprintf(line, sizeof line,
                "%s: %d/%zu cameras streaming, %llu sets, %llu published, inference p50 %.0f ms",
                h.state.c_str(), streaming, rig_.cameras.size(),
                static_cast<unsigned long long>(sets_in_.load()),
                static_cast<unsigned long long>(frames_published_.load()), lat.p50_ms);
  h.summary = line;
  if (!lost.empty()) h.summary += "; missing: " + lost;
  if (!h.worker_alive) h.summary += "; inference worker stalled";
  return h;
}

std::string Daemon::fatal_error() const {
  std::lock_guard<std::mutex> lock(fatal_mutex_);
  return fatal_error_;
}

void Daemon::publish_status_and_log(bool log) {
  const std::int64_t now = now_ns();
  const Health h = health();
  const auto cams = capture_->camera_status();
  const auto sync = capture_->synchronizer().stats();
  const auto ring = capture_->ring().stats();
  const double interval_s = std::max(1e-3, (now - last_metrics_ns_) / 1e9);

  transport::PipelineStatus status;
  status.rig = rig_.name;
  status.stamp_ns = mvpd::monotonic_ns();
  status.state = h.state;
  std::string cam_line;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    transport::CameraStatus cs;
    cs.name = cams[i].name;
    cs.frames = cams[i].counters.frames;
    cs.drops = cams[i].counters.drops;
    const std::uint64_t prev = i < last_camera_frames_.size() ? last_camera_frames_[i] : 0;
    cs.fps = static_cast<float>((cs.frames - std::min(prev, cs.frames)) / interval_s);
    status.cameras.push_back(cs);
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s %.1f fps %llu drops", cam_line.empty() ? "" : ", ",
                  cs.name.c_str(), cs.fps, static_cast<unsigned long long>(cs.drops));
    cam_line += buf;
  }
  status.sync_drops = sync.incomplete_sets;
  const auto inf = inference_latency_.summary();
  const auto e2e = end_to_end_latency_.summary();
  status.inference_fps =
      static_cast<float>((sets_inferred_.load() - last_metrics_inferred_) / interval_s);
  status.inference_p50_ms = static_cast<float>(inf.p50_ms);
  status.inference_p99_ms = static_cast<float>(inf.p99_ms);
  status.frames_published = frames_published_.load();
  status.publish_drops = publisher_->counters().frames_dropped + publish_errors_.load();
  if (auto s = publisher_->publish_status(status); !s.ok()) {
    spdlog::debug("status publish failed: {}", s.error().message);
  }
  if (!log) return;
  for (std::size_t i = 0; i < cams.size() && i < last_camera_frames_.size(); ++i) {
    last_camera_frames_[i] = cams[i].counters.frames;
  }
  last_metrics_ns_ = now;
  last_metrics_inferred_ = sets_inferred_.load();
  spdlog::info(
      "health: {} | cameras: {} | sync: {} sets, {} incomplete, skew max {:.1f} ms | "
      "ring: {}/{} used, {} dropped | inference: {:.1f} sets/s, p50 {:.0f} ms p99 {:.0f} ms "
      "(pre {:.0f} / backbone {:.0f} / decoder {:.0f} ms p50), {} errors | end-to-end p50 "
      "{:.0f} ms p99 {:.0f} ms | published {}",
      h.state, cam_line, sync.sets_emitted, sync.incomplete_sets, sync.skew_max_ns / 1e6, ring.size,
      ring.capacity, ring.dropped, status.inference_fps, inf.p50_ms, inf.p99_ms,
      preprocess_latency_.summary().p50_ms, backbone_latency_.summary().p50_ms,
      decoder_latency_.summary().p50_ms, inference_errors_.load(), e2e.p50_ms, e2e.p99_ms,
      frames_published_.load());
}

void Daemon::tick(SystemdNotifier& notifier) {
  const std::int64_t now = now_ns();
  const Health h = health();
  if (!ready_sent_ && h.frames_flowing) {
    notifier.ready();
    ready_sent_ = true;
    spdlog::info("frames flow: ready");
  }
  if (h.summary != last_status_) {
    notifier.status(h.summary);
    if (h.state != "running" || last_status_.rfind("running", 0) != 0) {
      spdlog::info("status: {}", h.summary);
    }
    last_status_ = h.summary;
  }
  // Ping only while the worker makes progress: a hung forward pass must let systemd restart us.
  if (h.worker_alive && now - last_ping_ns_ >= 1'000'000'000) {
    notifier.watchdog();
    last_ping_ns_ = now;
  }
  const bool log_due =
      now - last_metrics_ns_ >= static_cast<std::int64_t>(rig_.service.metrics_interval_s * 1e9);
  if (log_due || now - last_status_publish_ns_ >= 1'000'000'000) {
    publish_status_and_log(log_due);
    last_status_publish_ns_ = now;
  }
}

std::string Daemon::reload(const config::RigConfig& rig) {
  std::vector<std::string> restart;
  if (rig.service.log_level != rig_.service.log_level) {
    if (set_log_level(rig.service.log_level).ok()) {
      spdlog::info("reload: log level {} -> {}", rig_.service.log_level, rig.service.log_level);
    }
  }
  if (rig.inference.score_threshold != rig_.inference.score_threshold) {
    threshold_.store(rig.inference.score_threshold);
    spdlog::info("reload: score threshold {} -> {}", rig_.inference.score_threshold,
                 rig.inference.score_threshold);
  }
  // Everything below is baked into open devices, loaded weights or DDS entities.
  bool cameras_changed = rig.cameras.size() != rig_.cameras.size();
  for (std::size_t i = 0; !cameras_changed && i < rig.cameras.size(); ++i) {
    const auto& a = rig.cameras[i];
    const auto& b = rig_.cameras[i];
    cameras_changed = a.name != b.name || a.source.type != b.source.type ||
                      a.source.device != b.source.device || a.source.address != b.source.address ||
                      a.source.fps != b.source.fps || a.source.width != b.source.width ||
                      a.calibration.K != b.calibration.K || a.calibration.R != b.calibration.R ||
                      a.calibration.t != b.calibration.t ||
                      a.calibration.dist != b.calibration.dist;
  }
  if (cameras_changed) restart.push_back("cameras/calibration");
  if (rig.sync.tolerance_ms != rig_.sync.tolerance_ms ||
      rig.sync.ring_size != rig_.sync.ring_size || rig.sync.ring_policy != rig_.sync.ring_policy ||
      rig.sync.match != rig_.sync.match)
    restart.push_back("sync");
  if (rig.inference.model_config != rig_.inference.model_config ||
      rig.inference.checkpoint != rig_.inference.checkpoint ||
      rig.inference.device != rig_.inference.device ||
      rig.inference.precision != rig_.inference.precision ||
      rig.inference.threads != rig_.inference.threads ||
      rig.inference.enabled != rig_.inference.enabled)
    restart.push_back("inference model/device");
  const auto& t = rig.transport;
  const auto& o = rig_.transport;
  if (t.domain != o.domain || t.pose_topic != o.pose_topic ||
      t.skeleton_topic != o.skeleton_topic || t.status_topic != o.status_topic ||
      t.ros2_compatible != o.ros2_compatible || t.qos.reliability != o.qos.reliability ||
      t.qos.history_depth != o.qos.history_depth || t.qos.deadline_ms != o.qos.deadline_ms ||
      t.qos.liveliness_ms != o.qos.liveliness_ms || t.cyclonedds_xml != o.cyclonedds_xml)
    restart.push_back("transport (DDS QoS is fixed when a writer is created)");
  if (rig.name != rig_.name) restart.push_back("rig name");
  // Keep what is live; remember the rest as it runs now so the next SIGHUP compares correctly.
  rig_.service.log_level = rig.service.log_level;
  rig_.inference.score_threshold = rig.inference.score_threshold;
  rig_.service.metrics_interval_s = rig.service.metrics_interval_s;
  rig_.service.watchdog_s = rig.service.watchdog_s;
  std::string sentence;
  for (const auto& r : restart) sentence += (sentence.empty() ? "" : ", ") + r;
  return sentence.empty() ? "" : "changes to " + sentence + " need a restart";
}

}  // namespace mvpd::service
