#include "mvpd/config/compare.hpp"

#include <set>
#include <utility>

namespace mvpd::config {
namespace {

constexpr const char* kCameras = "cameras/calibration";
constexpr const char* kSync = "sync";
constexpr const char* kInference = "inference model/device";
constexpr const char* kTracking = "tracking (the tracker is built at start)";
constexpr const char* kTransport = "transport (DDS QoS is fixed when a writer is created)";
constexpr const char* kRigName = "rig name";
constexpr const char* kPreview = "service.preview (the preview encoder is built at start)";
constexpr const char* kRole = "service.role/frames (the node's parts are built at start)";
constexpr const char* kHttp = "service.http (the endpoints are bound at start)";

// Walks the fields of two configurations side by side. Each field() call classifies one field
// of one struct; `seen` records (struct, field) so that the completeness test can count them.
class Walker {
 public:
  explicit Walker(RigDiff* diff, std::set<std::pair<std::string, std::string>>* seen)
      : diff_(diff), seen_(seen) {}

  template <typename T>
  void field(const char* type, const std::string& prefix, const char* name, const T& a, const T& b,
             Reload reload, const char* group) {
    if (seen_ != nullptr) seen_->emplace(type, name);
    if (diff_ != nullptr && !(a == b)) {
      diff_->changes.push_back(
          {prefix + name, reload, reload == Reload::kRestart ? group : std::string()});
    }
  }

  void rig(const RigConfig& a, const RigConfig& b) {
    const char* T = "RigConfig";
    field(T, "", "source_file", a.source_file, b.source_file, Reload::kIgnored, "");
    field(T, "rig.", "name", a.name, b.name, Reload::kRestart, kRigName);
    // Units only say how the file spells lengths: RigConfig holds mm, so the lengths themselves
    // are compared where they are used.
    field(T, "rig.", "units", a.units, b.units, Reload::kIgnored, "");
    field(T, "rig.", "axes", a.axes, b.axes, Reload::kIgnored, "");
    if (seen_ != nullptr) seen_->emplace(T, "cameras");
    if (a.cameras.size() != b.cameras.size()) {
      if (diff_ != nullptr) diff_->changes.push_back({"cameras", Reload::kRestart, kCameras});
    }
    for (std::size_t i = 0; i < a.cameras.size() && i < b.cameras.size(); ++i) {
      camera("cameras[" + std::to_string(i) + "].", a.cameras[i], b.cameras[i]);
    }
    sync(a.sync, b.sync);
    inference(a.inference, b.inference);
    tracking(a.tracking, b.tracking);
    transport(a.transport, b.transport);
    service(a.service, b.service);
    if (seen_ != nullptr) {
      for (const char* f : {"sync", "inference", "tracking", "transport", "service"})
        seen_->emplace(T, f);
    }
  }

 private:
  void camera(const std::string& p, const CameraConfig& a, const CameraConfig& b) {
    const char* T = "CameraConfig";
    field(T, p, "name", a.name, b.name, Reload::kRestart, kCameras);
    if (seen_ != nullptr) seen_->emplace(T, "source");
    source(p + "source.", a.source, b.source);
    if (seen_ != nullptr) seen_->emplace(T, "calibration");
    calibration(p + "calibration.", a.calibration, b.calibration);
  }

  void source(const std::string& p, const SourceConfig& a, const SourceConfig& b) {
    const char* T = "SourceOptions";
    // Every source setting is applied when the device is opened.
    const Reload R = Reload::kRestart;
    if (seen_ != nullptr) seen_->emplace(T, "device");
    if (a.type() != b.type()) {
      if (diff_ != nullptr) diff_->changes.push_back({p + "type", R, kCameras});
    } else if (const auto* x = a.v4l2()) {
      const auto* y = b.v4l2();
      field("V4l2Options", p, "device", x->device, y->device, R, kCameras);
    } else if (const auto* x = a.gige()) {
      const auto* y = b.gige();
      const char* G = "GigeOptions";
      field(G, p, "address", x->address, y->address, R, kCameras);
      field(G, p, "serial", x->serial, y->serial, R, kCameras);
      field(G, p, "camera_name", x->camera_name, y->camera_name, R, kCameras);
      field(G, p, "packet_size", x->packet_size, y->packet_size, R, kCameras);
      field(G, p, "packet_resend", x->packet_resend, y->packet_resend, R, kCameras);
      field(G, p, "offset_x", x->offset_x, y->offset_x, R, kCameras);
      field(G, p, "offset_y", x->offset_y, y->offset_y, R, kCameras);
    } else if (const auto* x = a.replay()) {
      const auto* y = b.replay();
      const char* P = "ReplayOptions";
      field(P, p, "path", x->path, y->path, R, kCameras);
      field(P, p, "camera", x->camera, y->camera, R, kCameras);
      field(P, p, "loop", x->loop, y->loop, R, kCameras);
      field(P, p, "realtime", x->realtime, y->realtime, R, kCameras);
    } else if (const auto* x = a.synthetic()) {
      const auto* y = b.synthetic();
      field("SyntheticOptions", p, "persons", x->persons, y->persons, R, kCameras);
      field("SyntheticOptions", p, "seed", x->seed, y->seed, R, kCameras);
      field("SyntheticOptions", p, "scene", x->scene, y->scene, R, kCameras);
      field("SyntheticOptions", p, "board", x->board, y->board, R, kCameras);
      field("SyntheticOptions", p, "floor_frames", x->floor_frames, y->floor_frames, R, kCameras);
    } else if (const auto* x = a.dds()) {
      const auto* y = b.dds();
      field("DdsOptions", p, "rig", x->rig, y->rig, R, kCameras);
      field("DdsOptions", p, "camera", x->camera, y->camera, R, kCameras);
    }
    field(T, p, "width", a.width, b.width, R, kCameras);
    field(T, p, "height", a.height, b.height, R, kCameras);
    field(T, p, "fps", a.fps, b.fps, R, kCameras);
    field(T, p, "pixel_format", a.pixel_format, b.pixel_format, R, kCameras);
    field(T, p, "exposure_us", a.exposure_us, b.exposure_us, R, kCameras);
    field(T, p, "gain_db", a.gain_db, b.gain_db, R, kCameras);
    field(T, p, "trigger", a.trigger, b.trigger, R, kCameras);
    field(T, p, "trigger_line", a.trigger_line, b.trigger_line, R, kCameras);
    field(T, p, "buffers", a.buffers, b.buffers, R, kCameras);
  }

  void calibration(const std::string& p, const calib::Camera& a, const calib::Camera& b) {
    const char* T = "calib::Camera";
    const Reload R = Reload::kRestart;  // the model's view geometry is built from it
    field(T, p, "name", a.name, b.name, R, kCameras);
    field(T, p, "width", a.width, b.width, R, kCameras);
    field(T, p, "height", a.height, b.height, R, kCameras);
    field(T, p, "K", a.K, b.K, R, kCameras);
    field(T, p, "dist", a.dist, b.dist, R, kCameras);
    field(T, p, "R", a.R, b.R, R, kCameras);
    field(T, p, "t", a.t, b.t, R, kCameras);
  }

  void sync(const SyncConfig& a, const SyncConfig& b) {
    const char* T = "SyncOptions";
    const Reload R = Reload::kRestart;  // the synchronizer and ring are built at start
    const std::string p = "sync.";
    field(T, p, "tolerance_ms", a.tolerance_ms, b.tolerance_ms, R, kSync);
    field(T, p, "match", a.match, b.match, R, kSync);
    field(T, p, "use_device_timestamps", a.use_device_timestamps, b.use_device_timestamps, R,
          kSync);
    field(T, p, "incomplete", a.incomplete, b.incomplete, R, kSync);
    field(T, p, "ring_size", a.ring_size, b.ring_size, R, kSync);
    field(T, p, "ring_policy", a.ring_policy, b.ring_policy, R, kSync);
    field(T, p, "max_wait_ms", a.max_wait_ms, b.max_wait_ms, R, kSync);
  }

  void inference(const InferenceConfig& a, const InferenceConfig& b) {
    const char* T = "InferenceConfig";
    const Reload R = Reload::kRestart;  // weights are loaded once, onto one device
    const std::string p = "inference.";
    field(T, p, "enabled", a.enabled, b.enabled, R, kInference);
    field(T, p, "model_config", a.model_config, b.model_config, R, kInference);
    field(T, p, "checkpoint", a.checkpoint, b.checkpoint, R, kInference);
    field(T, p, "device", a.device, b.device, R, kInference);
    field(T, p, "precision", a.precision, b.precision, R, kInference);
    // The worker reads the threshold per frame set.
    field(T, p, "score_threshold", a.score_threshold, b.score_threshold, Reload::kHot, "");
    field(T, p, "threads", a.threads, b.threads, R, kInference);
    // Derived from model_config, which is compared above.
    field(T, p, "model_views", a.model_views, b.model_views, Reload::kIgnored, "");
  }

  // Every tracking setting needs a restart: the inference worker builds its Tracker once, and
  // changing the options under live tracks (gates, filters, bones) would give them state the
  // new options never made. Restarting also restarts ids at 1, as docs/tracking.md promises.
  void tracking(const TrackingConfig& a, const TrackingConfig& b) {
    const Reload R = Reload::kRestart;
    const std::string p = "tracking.";
    field("TrackingConfig", p, "enabled", a.enabled, b.enabled, R, kTracking);
    if (seen_ != nullptr) seen_->emplace("TrackingConfig", "options");
    const char* T = "TrackerOptions";
    const tracking::TrackerOptions& x = a.options;
    const tracking::TrackerOptions& y = b.options;
    field(T, p, "num_joints", x.num_joints, y.num_joints, R, kTracking);
    field(T, p, "joint_confidence_threshold", x.joint_confidence_threshold,
          y.joint_confidence_threshold, R, kTracking);
    field(T, p, "nms_distance_mm", x.nms_distance_mm, y.nms_distance_mm, R, kTracking);
    field(T, p, "nms_fuse", x.nms_fuse, y.nms_fuse, R, kTracking);
    field(T, p, "gate_mm", x.gate_mm, y.gate_mm, R, kTracking);
    field(T, p, "gate_growth_mm_per_s", x.gate_growth_mm_per_s, y.gate_growth_mm_per_s, R,
          kTracking);
    field(T, p, "rescue_s", x.rescue_s, y.rescue_s, R, kTracking);
    field(T, p, "new_track_min_score", x.new_track_min_score, y.new_track_min_score, R, kTracking);
    field(T, p, "confirm_hits", x.confirm_hits, y.confirm_hits, R, kTracking);
    field(T, p, "confirm_window", x.confirm_window, y.confirm_window, R, kTracking);
    field(T, p, "coast_s", x.coast_s, y.coast_s, R, kTracking);
    field(T, p, "delete_s", x.delete_s, y.delete_s, R, kTracking);
    field(T, p, "coast_age_ratio", x.coast_age_ratio, y.coast_age_ratio, R, kTracking);
    field(T, p, "extrapolate_s", x.extrapolate_s, y.extrapolate_s, R, kTracking);
    field(T, p, "include_tentative", x.include_tentative, y.include_tentative, R, kTracking);
    field(T, p, "filter", x.filter, y.filter, R, kTracking);
    if (seen_ != nullptr) seen_->emplace(T, "one_euro");
    const char* E = "OneEuroOptions";
    const std::string e = "tracking.one_euro.";
    field(E, e, "min_cutoff_hz", x.one_euro.min_cutoff_hz, y.one_euro.min_cutoff_hz, R, kTracking);
    field(E, e, "beta_per_mm", x.one_euro.beta_per_mm, y.one_euro.beta_per_mm, R, kTracking);
    field(E, e, "d_cutoff_hz", x.one_euro.d_cutoff_hz, y.one_euro.d_cutoff_hz, R, kTracking);
    if (seen_ != nullptr) seen_->emplace(T, "kalman");
    const char* K = "KalmanOptions";
    const std::string k = "tracking.kalman.";
    field(K, k, "process_noise_mm_s2", x.kalman.process_noise_mm_s2, y.kalman.process_noise_mm_s2,
          R, kTracking);
    field(K, k, "measurement_noise_mm", x.kalman.measurement_noise_mm,
          y.kalman.measurement_noise_mm, R, kTracking);
    field(K, k, "initial_velocity_std_mm_s", x.kalman.initial_velocity_std_mm_s,
          y.kalman.initial_velocity_std_mm_s, R, kTracking);
    field(K, k, "output_process_noise_mm_s2", x.kalman.output_process_noise_mm_s2,
          y.kalman.output_process_noise_mm_s2, R, kTracking);
    field(T, p, "bones", x.bones, y.bones, R, kTracking);
    field(T, p, "bone_tolerance", x.bone_tolerance, y.bone_tolerance, R, kTracking);
    field(T, p, "bone_outlier_weight", x.bone_outlier_weight, y.bone_outlier_weight, R, kTracking);
    field(T, p, "bone_warmup_hits", x.bone_warmup_hits, y.bone_warmup_hits, R, kTracking);
    field(T, p, "agreement_mm", x.agreement_mm, y.agreement_mm, R, kTracking);
    field(T, p, "confidence_time_constant_s", x.confidence_time_constant_s,
          y.confidence_time_constant_s, R, kTracking);
    if (seen_ != nullptr) seen_->emplace(T, "appearance");
    const char* A = "AppearanceOptions";
    const std::string ap = "tracking.appearance.";
    field(A, ap, "enabled", x.appearance.enabled, y.appearance.enabled, R, kTracking);
    field(A, ap, "weight_mm", x.appearance.weight_mm, y.appearance.weight_mm, R, kTracking);
    field(A, ap, "gate", x.appearance.gate, y.appearance.gate, R, kTracking);
    field(A, ap, "min_bones", x.appearance.min_bones, y.appearance.min_bones, R, kTracking);
    field(A, ap, "window", x.appearance.window, y.appearance.window, R, kTracking);
  }

  void transport(const TransportConfig& a, const TransportConfig& b) {
    const char* T = "TransportConfig";
    const Reload R = Reload::kRestart;
    const std::string p = "transport.";
    field(T, p, "domain", a.domain, b.domain, R, kTransport);
    field(T, p, "pose_topic", a.pose_topic, b.pose_topic, R, kTransport);
    field(T, p, "skeleton_topic", a.skeleton_topic, b.skeleton_topic, R, kTransport);
    field(T, p, "status_topic", a.status_topic, b.status_topic, R, kTransport);
    field(T, p, "preview_topic", a.preview_topic, b.preview_topic, R, kTransport);
    field(T, p, "frames_topic", a.frames_topic, b.frames_topic, R, kTransport);
    field(T, p, "ros2_compatible", a.ros2_compatible, b.ros2_compatible, R, kTransport);
    if (seen_ != nullptr) seen_->emplace(T, "qos");
    const char* Q = "QosConfig";
    const std::string q = "transport.qos.";
    field(Q, q, "reliability", a.qos.reliability, b.qos.reliability, R, kTransport);
    field(Q, q, "history_depth", a.qos.history_depth, b.qos.history_depth, R, kTransport);
    field(Q, q, "deadline_ms", a.qos.deadline_ms, b.qos.deadline_ms, R, kTransport);
    field(Q, q, "liveliness_ms", a.qos.liveliness_ms, b.qos.liveliness_ms, R, kTransport);
    field(T, p, "cyclonedds_xml", a.cyclonedds_xml, b.cyclonedds_xml, R, kTransport);
    // The publisher is created with its timeout.
    field(T, p, "publish_timeout_ms", a.publish_timeout_ms, b.publish_timeout_ms, R, kTransport);
    // Checked against discovery by the running daemon from its start.
    field(T, p, "allow_redundant_publishers", a.allow_redundant_publishers,
          b.allow_redundant_publishers, R, kTransport);
  }

  void service(const ServiceConfig& a, const ServiceConfig& b) {
    const char* T = "ServiceConfig";
    const std::string p = "service.";
    // The role decides which parts the daemon builds; the frame writer is created at start.
    field(T, p, "role", a.role, b.role, Reload::kRestart, kRole);
    if (seen_ != nullptr) seen_->emplace(T, "frames");
    field("FramesConfig", "service.frames.", "encoding", a.frames.encoding, b.frames.encoding,
          Reload::kRestart, kRole);
    field("FramesConfig", "service.frames.", "jpeg_quality", a.frames.jpeg_quality,
          b.frames.jpeg_quality, Reload::kRestart, kRole);
    field(T, p, "log_level", a.log_level, b.log_level, Reload::kHot, "");
    field(T, p, "watchdog_s", a.watchdog_s, b.watchdog_s, Reload::kHot, "");
    field(T, p, "metrics_interval_s", a.metrics_interval_s, b.metrics_interval_s, Reload::kHot, "");
    // The HTTP server is bound once, at start.
    field(T, p, "http_listen", a.http_listen, b.http_listen, Reload::kRestart, kHttp);
    if (seen_ != nullptr) seen_->emplace(T, "preview");
    preview(a.preview, b.preview);
  }

  // The encoder thread and the preview writer are created with the daemon.
  void preview(const PreviewConfig& a, const PreviewConfig& b) {
    const char* T = "PreviewConfig";
    const Reload R = Reload::kRestart;
    const std::string p = "service.preview.";
    field(T, p, "enabled", a.enabled, b.enabled, R, kPreview);
    field(T, p, "rate_hz", a.rate_hz, b.rate_hz, R, kPreview);
    field(T, p, "width", a.width, b.width, R, kPreview);
    field(T, p, "quality", a.quality, b.quality, R, kPreview);
  }

  RigDiff* diff_;
  std::set<std::pair<std::string, std::string>>* seen_;
};

}  // namespace

bool RigDiff::restart_needed() const {
  for (const auto& c : changes)
    if (c.reload == Reload::kRestart) return true;
  return false;
}

bool RigDiff::changed(const std::string& field) const {
  for (const auto& c : changes)
    if (c.field == field) return true;
  return false;
}

std::string RigDiff::restart_sentence() const {
  std::vector<std::string> groups;
  for (const auto& c : changes) {
    if (c.reload != Reload::kRestart) continue;
    bool have = false;
    for (const auto& g : groups) have = have || g == c.group;
    if (!have) groups.push_back(c.group);
  }
  // The daemon has always named the rig after the others.
  std::string s;
  bool rig_name = false;
  for (const auto& g : groups) {
    if (g == kRigName) {
      rig_name = true;
      continue;
    }
    s += (s.empty() ? "" : ", ") + g;
  }
  if (rig_name) s += (s.empty() ? "" : ", ") + std::string(kRigName);
  return s.empty() ? "" : "changes to " + s + " need a restart";
}

RigDiff compare(const RigConfig& old, const RigConfig& now) {
  RigDiff diff;
  Walker(&diff, nullptr).rig(old, now);
  return diff;
}

std::map<std::string, int> classified_field_counts() {
  RigConfig rig;
  rig.cameras.resize(5);
  rig.cameras[0].source.device = capture::V4l2Options{};
  rig.cameras[1].source.device = capture::GigeOptions{};
  rig.cameras[2].source.device = capture::ReplayOptions{};
  rig.cameras[3].source.device = capture::SyntheticOptions{};
  rig.cameras[4].source.device = capture::DdsOptions{};
  std::set<std::pair<std::string, std::string>> seen;
  Walker(nullptr, &seen).rig(rig, rig);
  std::map<std::string, int> counts;
  for (const auto& [type, name] : seen) ++counts[type];
  return counts;
}

}  // namespace mvpd::config
