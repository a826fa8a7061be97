#include "mvpd/service/daemon.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "frame_link.hpp"
#include "inference_worker.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd/base/log.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/config/compare.hpp"
#include "mvpd/http/server.hpp"
#include "mvpd/inference/pipeline.hpp"
#include "mvpd/stage/setup.hpp"
#include "mvpd/tracking/tracker.hpp"
#include "mvpd/transport/frames.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/publisher.hpp"
#include "preview.hpp"

namespace mvpd::service {
namespace {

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
  last_camera_frames_.assign(rig.cameras.size(), 0);
}

Daemon::~Daemon() {
  stop();
  // Join the HTTP threads while everything they read still exists, http_ itself included: a
  // /metrics handler reads http_ (its counters), and unique_ptr::reset() clears the pointer
  // before the server's destructor joins the workers (a data race TSan found while a scrape ran
  // during shutdown). So stop first, then release.
  if (http_) http_->stop();
  http_.reset();
}

Result<std::unique_ptr<Daemon>> Daemon::create(const config::RigConfig& rig,
                                               const DaemonOptions& options) {
  std::unique_ptr<Daemon> d(new Daemon(rig, options));
  const bool capture_role = rig.service.role == config::ServiceRole::kCapture;
  const transport::Options& topts = rig.transport;
  capture::PipelineOptions po;
  // Synthetic people on the real-time grid: the synthetic cameras of separate nodes (a rig split
  // across capture nodes) and of a single-process run show the same frame at the same instant.
  po.synthetic_shared_clock = true;
  d->remote_.assign(rig.cameras.size(), nullptr);
  bool any_remote = false;
  for (const auto& c : rig.cameras) any_remote = any_remote || c.source.dds() != nullptr;
  if (any_remote) {
    MVPD_ASSIGN_OR_RETURN(d->frame_subscriber_, transport::FrameSubscriber::create(topts));
    Daemon* self = d.get();
    po.external_sources = [self](const capture::RigOptions& r,
                                 int index) -> Result<std::unique_ptr<capture::Source>> {
      const capture::CameraOptions& cam = r.cameras[static_cast<std::size_t>(index)];
      const capture::DdsOptions* o = cam.source.dds();
      if (o == nullptr) return make_error(ErrorCode::kInternal, "not a dds camera");
      MVPD_ASSIGN_OR_RETURN(transport::FrameChannel * channel,
                            self->frame_subscriber_->add_camera(o->rig, o->camera));
      auto source = std::make_unique<DdsSource>(cam.name, index, cam, *channel);
      self->remote_[static_cast<std::size_t>(index)] = source.get();
      return std::unique_ptr<capture::Source>(std::move(source));
    };
  }
  MVPD_ASSIGN_OR_RETURN(d->capture_, capture::CapturePipeline::create(rig, po));
  if (capture_role) {
    MVPD_ASSIGN_OR_RETURN(
        d->frame_publisher_,
        transport::FramePublisher::create(topts, transport::this_process_identity(rig.name)));
    MVPD_ASSIGN_OR_RETURN(d->forwarder_, FrameForwarder::create(rig, *d->frame_publisher_));
    spdlog::info(
        "capture node: publishing {} camera(s) on {} as {}{}", rig.cameras.size(),
        transport::dds_topic_name(topts, topts.frames_topic),
        rig.service.frames.encoding == config::FrameEncoding::kRaw ? "raw pixels" : "JPEG quality ",
        rig.service.frames.encoding == config::FrameEncoding::kRaw
            ? std::string()
            : std::to_string(rig.service.frames.jpeg_quality));
  }
  // The publisher before the model: DDS discovery of another publisher of this rig (checked by
  // start()) runs while the model loads. Its identity goes into the pose writer's user data.
  MVPD_ASSIGN_OR_RETURN(
      d->publisher_,
      transport::PosePublisher::create(rig.transport, transport::this_process_identity(rig.name)));
  if (rig.inference.enabled && !capture_role) {
    spdlog::info("loading model {} on {}", rig.inference.checkpoint, rig.inference.device);
    MVPD_ASSIGN_OR_RETURN(d->inference_,
                          stage::make_inference_pipeline(rig, &d->cancel_inference_));
  }
  WorkerOptions wo;
  wo.rig_name = rig.name;
  wo.device = rig.inference.device;
  wo.views = rig.cameras.size();
  wo.score_threshold = rig.inference.score_threshold;
  wo.stall_after_sets = options.stall_after_sets;
  std::optional<tracking::Tracker> tracker;
  if (rig.tracking.enabled && d->inference_) {
    // The tracker takes the model's poses as they are: a different joint count would make it
    // ignore every detection and publish nothing, so refuse the rig instead (exit 2).
    const int joints = d->inference_->config().output_joints();
    if (rig.tracking.options.num_joints != joints) {
      return make_error(ErrorCode::kInvalidInput,
                        rig.source_file + ": tracking.num_joints is " +
                            std::to_string(rig.tracking.options.num_joints) + " but the model " +
                            rig.inference.model_config + " predicts " + std::to_string(joints) +
                            " joints (set tracking.num_joints and tracking.bones for that "
                            "skeleton, or tracking.enabled: false)");
    }
    MVPD_ASSIGN_OR_RETURN(tracking::Tracker t, tracking::Tracker::create(rig.tracking.options));
    tracker.emplace(std::move(t));
    const auto& o = rig.tracking.options;
    spdlog::info(
        "tracking on: {} filter (kalman output process noise {} mm/s^2; 0: none), NMS {} mm, "
        "gate {} mm, rescue {} s, {} hits in {} to confirm, coast {} s (at most {} x the time "
        "seen; 0: no limit), delete {} s, extrapolate {} s, {} bones checked",
        o.filter == tracking::FilterType::kKalman ? "kalman" : "one_euro",
        o.kalman.output_process_noise_mm_s2, o.nms_distance_mm, o.gate_mm, o.rescue_s,
        o.confirm_hits, o.confirm_window, o.coast_s, o.coast_age_ratio, o.delete_s, o.extrapolate_s,
        o.bones.size());
  } else if (d->inference_) {
    spdlog::info("tracking off: publishing the network's persons with id 0");
  }
  std::optional<appearance::Describer> describer;
  if (tracker && rig.tracking.options.appearance.enabled) {
    MVPD_ASSIGN_OR_RETURN(appearance::Describer made, stage::make_describer(rig));
    describer.emplace(std::move(made));
    const auto& a = rig.tracking.options.appearance;
    spdlog::info("tracking appearance on: {} bone colours, weight {} mm, gate {}, window {}",
                 rig.tracking.options.bones.size(), a.weight_mm, a.gate, a.window);
  }
  d->worker_ = std::make_unique<InferenceWorker>(*d->capture_, d->inference_.get(), *d->publisher_,
                                                 std::move(wo), std::move(tracker));
  if (describer) d->worker_->set_describer(std::move(*describer));
  if (d->forwarder_) d->worker_->set_forwarder(d->forwarder_.get());
  if (rig.service.preview.enabled) {
    MVPD_ASSIGN_OR_RETURN(d->preview_, PreviewEncoder::create(rig, rig.transport));
    d->worker_->set_preview(d->preview_.get());
    spdlog::info("camera previews on: {} Hz, {} px wide, quality {}, topic {}",
                 rig.service.preview.rate_hz, rig.service.preview.width,
                 rig.service.preview.quality, rig.transport.preview_topic);
  }
  return d;
}

Status Daemon::start() {
  if (started_) return make_error(ErrorCode::kInternal, "the daemon was already started");
  started_ = true;
  MVPD_TRY(check_duplicate_publishers());
  const bool shelf = inference_ && inference_->config().output_joints() == 14;
  MVPD_TRY(publisher_->publish_skeleton(shelf ? transport::shelf14_skeleton(rig_.name)
                                              : transport::panoptic15_skeleton(rig_.name)));
  start_ns_ = monotonic_ns();
  // Before the cameras: a port in use stops the start early, and /healthz says "starting" while
  // the devices open.
  if (Status http = start_http(); !http.ok()) {
    // The same rig YAML started twice collides on its HTTP port before DDS discovery may have
    // shown the first instance (it takes tens of milliseconds). The duplicate is the error
    // that names what to do, so give discovery up to a second to report it; this path runs
    // once, only when the start has failed already.
    if (auto others = publisher_->wait_for_other_writers_of_rig(std::chrono::seconds(1));
        !others.ok())
      spdlog::debug("cannot read DDS discovery: {}", others.error().message);
    MVPD_TRY(check_duplicate_publishers());
    return http;
  }
  if (frame_subscriber_) MVPD_TRY(frame_subscriber_->start());
  MVPD_TRY(capture_->start());
  last_metrics_ns_ = monotonic_ns();
  if (preview_) preview_->start();
  worker_->start();
  return {};
}

void Daemon::stop() {
  if (stopping_.exchange(true)) return;
  cancel_inference_.store(true);
  // Closing the ring wakes the worker's pop(); the cameras stop within one frame wait.
  if (capture_) capture_->stop();
  if (worker_) worker_->stop();
  if (preview_) preview_->stop();
  if (frame_subscriber_) frame_subscriber_->stop();
}

Health Daemon::health() const {
  return assess_health(health_inputs());
}

namespace {
// A camera whose last bad frame is this recent keeps the daemon degraded: two health ticks at the
// default metrics interval, so one corrupt frame shows and a recovered camera clears soon.
constexpr std::int64_t kBadFrameWindowNs = 5'000'000'000;
}  // namespace

HealthInputs Daemon::health_inputs() const {
  HealthInputs in;
  in.stopping = stopping_.load();
  in.now_ns = monotonic_ns();
  in.worker_heartbeat_ns = worker_->heartbeat_ns();
  in.watchdog_ns = static_cast<std::int64_t>(rig_.service.watchdog_s * 1e9);
  const WorkerCounters c = worker_->counters();
  in.frames_flowing = inference_ ? c.frames_published > 0 : c.sets_in > 0;
  in.sets_in = c.sets_in;
  in.frames_published = c.frames_published;
  in.inference_p50_ms = worker_->latency().inference.summary().p50_ms;
  for (const auto& cam : capture_->camera_status()) {
    CameraHealth ch;
    ch.name = cam.name;
    ch.streaming = cam.state == capture::CameraState::kStreaming;
    if (!ch.streaming) {
      ch.detail = std::string(state_name(cam.state)) +
                  (cam.last_error.empty() ? "" : " (" + cam.last_error + ")");
    } else if (cam.last_bad_frame_ns != 0 &&
               in.now_ns - cam.last_bad_frame_ns < kBadFrameWindowNs) {
      ch.problem = "delivers bad frames (" + std::to_string(cam.counters.decode_errors) +
                   " so far; last: " + cam.last_error + ")";
    }
    in.cameras.push_back(std::move(ch));
  }
  return in;
}

std::optional<Error> Daemon::fatal_error() const {
  if (duplicate_) return duplicate_;
  return worker_->fatal_error();
}

Status Daemon::check_duplicate_publishers() {
  auto others = publisher_->other_writers_of_rig();
  if (!others.ok()) {
    spdlog::debug("cannot read DDS discovery: {}", others.error().message);
    return {};
  }
  const transport::WriterIdentity& self = publisher_->identity();
  const std::string topic = rig_.transport.pose_topic;
  for (const auto& other : *others) {
    const bool reported = std::find(peers_reported_.begin(), peers_reported_.end(), other.guid) !=
                          peers_reported_.end();
    if (rig_.transport.allow_redundant_publishers) {
      if (!reported)
        spdlog::info(
            "redundant publisher of rig '{}' on {} (domain {}): {} "
            "(allowed by transport.allow_redundant_publishers)",
            rig_.name, topic, rig_.transport.domain, transport::describe(other));
    } else if (transport::started_after(self, other)) {
      return make_error(ErrorCode::kUnavailable,
                        "another mvpd already publishes rig '" + rig_.name + "' on " + topic +
                            " (domain " + std::to_string(rig_.transport.domain) +
                            "): " + transport::describe(other) +
                            "; stop it, give this rig another name, topic or domain, or set "
                            "transport.allow_redundant_publishers: true");
    } else if (!reported) {
      spdlog::warn(
          "another mvpd started publishing rig '{}' on {} (domain {}): {}; it started "
          "later and will stop",
          rig_.name, topic, rig_.transport.domain, transport::describe(other));
    }
    if (!reported) peers_reported_.push_back(other.guid);
  }
  return {};
}

void Daemon::publish_status_and_log(bool log) {
  const std::int64_t now = monotonic_ns();
  const Health h = health();
  const auto cams = capture_->camera_status();
  const auto sync = capture_->synchronizer().stats();
  const auto ring = capture_->ring().stats();
  const double interval_s = std::max(1e-3, (now - last_metrics_ns_) / 1e9);

  transport::PipelineStatus status;
  status.rig = rig_.name;
  status.stamp_ns = mvpd::monotonic_ns();
  status.state = to_string(h.state);
  std::string cam_line;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    transport::CameraStatus cs;
    cs.name = cams[i].name;
    cs.frames = cams[i].counters.frames;
    cs.drops = cams[i].counters.drops;
    cs.state = state_name(cams[i].state);
    if (i < remote_.size() && remote_[i] != nullptr) {
      const transport::FrameChannelStats link = remote_[i]->link_stats();
      cs.clock_offset_ms = static_cast<float>(link.clock_offset_ns / 1e6);
      cs.source_host = link.writer.host.empty() ? "?" : link.writer.host;
      cs.source_pid = link.writer.pid;
    }
    const std::uint64_t prev = i < last_camera_frames_.size() ? last_camera_frames_[i] : 0;
    cs.fps = static_cast<float>((cs.frames - std::min(prev, cs.frames)) / interval_s);
    status.cameras.push_back(cs);
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s %.1f fps %llu drops", cam_line.empty() ? "" : ", ",
                  cs.name.c_str(), cs.fps, static_cast<unsigned long long>(cs.drops));
    cam_line += buf;
  }
  status.sync_drops = sync.incomplete_sets;
  const WorkerCounters counters = worker_->counters();
  const WorkerLatency& latency = worker_->latency();
  const auto inf = latency.inference.summary();
  const auto e2e = latency.end_to_end.summary();
  status.inference_fps =
      static_cast<float>((counters.sets_inferred - last_metrics_inferred_) / interval_s);
  status.inference_p50_ms = static_cast<float>(inf.p50_ms);
  status.inference_p99_ms = static_cast<float>(inf.p99_ms);
  status.frames_published = counters.frames_published;
  status.publish_drops = publisher_->counters().frames_dropped + counters.publish_errors;
  if (forwarder_) {
    // A capture node publishes frames, not poses: its counts are the frames'.
    const ForwarderCounters fc = forwarder_->counters();
    status.frames_published = fc.frames;
    status.publish_drops = fc.publish_errors + fc.encode_errors;
  }
  {
    std::lock_guard<std::mutex> lock(rates_mutex_);
    camera_fps_.clear();
    for (const auto& c : status.cameras) camera_fps_.push_back(c.fps);
    inference_fps_ = status.inference_fps;
  }
  if (auto s = publisher_->publish_status(status); !s.ok()) {
    spdlog::debug("status publish failed: {}", s.error().message);
  }
  if (!log) return;
  std::string tracking_part;
  if (rig_.tracking.enabled && inference_) {
    tracking_part = " | tracking: " + std::to_string(counters.live_tracks) + " live tracks, " +
                    std::to_string(counters.tracks_created) + " ids so far";
  }
  if (forwarder_) {
    const transport::FramePublisherCounters pc = frame_publisher_->counters();
    tracking_part += " | frames out: " + std::to_string(pc.published) + " sent (" +
                     std::to_string(pc.bytes >> 20) + " MiB), " + std::to_string(pc.timeouts) +
                     " timeouts, " + std::to_string(pc.failures) + " failures, " +
                     std::to_string(frame_publisher_->matched_subscribers()) + " readers";
  }
  if (frame_subscriber_) {
    tracking_part += " | frames in: " + std::to_string(frame_subscriber_->ignored()) +
                     " of unlisted cameras ignored, " +
                     std::to_string(frame_subscriber_->rejected()) + " refused";
    for (std::size_t i = 0; i < remote_.size(); ++i) {
      if (remote_[i] == nullptr) continue;
      const transport::FrameChannelStats link = remote_[i]->link_stats();
      char buf[200];
      std::snprintf(buf, sizeof buf, ", %s: %llu gaps %llu overflow, offset %.2f ms",
                    rig_.cameras[i].name.c_str(), static_cast<unsigned long long>(link.seq_gaps),
                    static_cast<unsigned long long>(link.overflow), link.clock_offset_ns / 1e6);
      tracking_part += buf;
    }
  }
  if (preview_) {
    const PreviewCounters pc = preview_->counters();
    tracking_part += " | previews: " + std::to_string(pc.published) + " sent, " +
                     std::to_string(pc.overwritten) + " overwritten, " +
                     std::to_string(pc.encode_errors + pc.publish_errors) + " errors";
  }
  for (std::size_t i = 0; i < cams.size() && i < last_camera_frames_.size(); ++i) {
    last_camera_frames_[i] = cams[i].counters.frames;
  }
  last_metrics_ns_ = now;
  last_metrics_inferred_ = counters.sets_inferred;
  spdlog::info(
      "health: {} | cameras: {} | sync: {} sets, {} incomplete, skew max {:.1f} ms | "
      "ring: {}/{} used, {} overwritten | inference: {:.1f} sets/s, p50 {:.0f} ms p99 {:.0f} ms "
      "(pre {:.0f} / backbone {:.0f} / decoder {:.0f} ms p50), {} errors | end-to-end p50 "
      "{:.0f} ms p99 {:.0f} ms | published {}{}",
      to_string(h.state), cam_line, sync.sets_emitted, sync.incomplete_sets, sync.skew_max_ns / 1e6,
      ring.size, ring.capacity, ring.overwritten, status.inference_fps, inf.p50_ms, inf.p99_ms,
      latency.preprocess.summary().p50_ms, latency.backbone.summary().p50_ms,
      latency.decoder.summary().p50_ms, counters.inference_errors, e2e.p50_ms, e2e.p99_ms,
      counters.frames_published, tracking_part);
}

void Daemon::tick(SystemdNotifier& notifier) {
  if (!duplicate_) {
    // Two instances started together both pass start(); the later one finds out here.
    if (Status s = check_duplicate_publishers(); !s.ok()) duplicate_ = s.error();
  }
  const std::int64_t now = monotonic_ns();
  monitor_.update(health(), now, notifier);
  const bool log_due =
      now - last_metrics_ns_ >= static_cast<std::int64_t>(rig_.service.metrics_interval_s * 1e9);
  if (log_due || now - last_status_publish_ns_ >= 1'000'000'000) {
    publish_status_and_log(log_due);
    last_status_publish_ns_ = now;
  }
}

std::string Daemon::reload(const config::RigConfig& rig) {
  // The schema classifies every field (config/compare.hpp). Of the hot ones, these two need an
  // action; the others (the watchdog and metrics periods) are read from rig_ as the daemon runs.
  // Everything else is baked into open devices, loaded weights or DDS entities.
  const config::RigDiff diff = config::compare(rig_, rig);
  if (diff.changed("service.log_level") && set_log_level(rig.service.log_level).ok())
    spdlog::info("reload: log level {} -> {}", rig_.service.log_level, rig.service.log_level);
  if (diff.changed("inference.score_threshold")) {
    worker_->set_score_threshold(rig.inference.score_threshold);
    spdlog::info("reload: score threshold {} -> {}", rig_.inference.score_threshold,
                 rig.inference.score_threshold);
  }
  // Keep what is live; remember the rest as it runs now so the next SIGHUP compares correctly.
  config::take_hot(rig_, rig);
  return diff.restart_sentence();
}

}  // namespace mvpd::service
