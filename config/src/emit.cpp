#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>

#include "mvpd/calibration/yaml_io.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/config/yaml/reader.hpp"

namespace mvpd::config {
namespace {

YAML::Node num(double v) {
  return YAML::Node(format_double(v));
}

// The shortest text that reads back as the same float (0.1, not 0.10000000149011612).
YAML::Node num32(float v) {
  char buf[32];
  for (int precision = 1; precision <= 9; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, static_cast<double>(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  return YAML::Node(std::string(buf));
}

template <typename T>
void kv(YAML::Emitter& out, const char* key, const T& value) {
  out << YAML::Key << key << YAML::Value << value;
}

void emit_source(YAML::Emitter& out, const SourceConfig& s) {
  out << YAML::BeginMap;
  kv(out, "type", to_string(s.type()));
  if (const auto* v = s.v4l2()) {
    kv(out, "device", v->device);
  } else if (const auto* g = s.gige()) {
    if (!g->address.empty()) kv(out, "address", g->address);
    if (!g->serial.empty()) kv(out, "serial", g->serial);
    if (!g->camera_name.empty()) kv(out, "camera_name", g->camera_name);
    kv(out, "packet_size", g->packet_size);
    kv(out, "packet_resend", g->packet_resend);
    kv(out, "offset_x", g->offset_x);
    kv(out, "offset_y", g->offset_y);
  } else if (const auto* r = s.replay()) {
    kv(out, "path", r->path);
    kv(out, "camera", r->camera);
    kv(out, "loop", r->loop);
    kv(out, "realtime", r->realtime);
  } else if (const auto* y = s.synthetic()) {
    kv(out, "persons", y->persons);
    kv(out, "seed", y->seed);
    if (y->scene == capture::SyntheticSceneKind::kActors) kv(out, "scene", "actors");
    if (y->scene == capture::SyntheticSceneKind::kCharuco) {
      kv(out, "scene", "charuco");
      kv(out, "board", y->board);
      if (y->floor_frames > 0) kv(out, "floor_frames", y->floor_frames);
    }
  } else if (const auto* d = s.dds()) {
    kv(out, "rig", d->rig);
    kv(out, "camera", d->camera);
  }
  kv(out, "width", s.width);
  kv(out, "height", s.height);
  kv(out, "fps", num(s.fps));
  kv(out, "pixel_format", s.pixel_format);
  if (s.exposure_us)
    kv(out, "exposure_us", num(*s.exposure_us));
  else
    kv(out, "exposure_us", "auto");
  if (s.gain_db)
    kv(out, "gain_db", num(*s.gain_db));
  else
    kv(out, "gain_db", "auto");
  kv(out, "trigger", to_string(s.trigger));
  kv(out, "trigger_line", s.trigger_line);
  kv(out, "buffers", s.buffers);
  out << YAML::EndMap;
}

void emit_tracking(YAML::Emitter& out, const TrackingConfig& t) {
  const tracking::TrackerOptions& o = t.options;
  out << YAML::BeginMap;
  kv(out, "enabled", t.enabled);
  kv(out, "num_joints", o.num_joints);
  kv(out, "joint_confidence_threshold", num32(o.joint_confidence_threshold));
  kv(out, "nms_distance_mm", num(o.nms_distance_mm));
  kv(out, "nms_fuse", o.nms_fuse);
  kv(out, "gate_mm", num(o.gate_mm));
  kv(out, "gate_growth_mm_per_s", num(o.gate_growth_mm_per_s));
  kv(out, "rescue_s", num(o.rescue_s));
  kv(out, "new_track_min_score", num32(o.new_track_min_score));
  kv(out, "confirm_hits", o.confirm_hits);
  kv(out, "confirm_window", o.confirm_window);
  kv(out, "coast_s", num(o.coast_s));
  kv(out, "delete_s", num(o.delete_s));
  kv(out, "coast_age_ratio", num(o.coast_age_ratio));
  kv(out, "extrapolate_s", num(o.extrapolate_s));
  kv(out, "include_tentative", o.include_tentative);
  kv(out, "filter", o.filter == tracking::FilterType::kOneEuro ? "one_euro" : "kalman");
  out << YAML::Key << "one_euro" << YAML::Value << YAML::Flow << YAML::BeginMap;
  kv(out, "min_cutoff_hz", num(o.one_euro.min_cutoff_hz));
  kv(out, "beta_per_mm", num(o.one_euro.beta_per_mm));
  kv(out, "d_cutoff_hz", num(o.one_euro.d_cutoff_hz));
  out << YAML::EndMap;
  out << YAML::Key << "kalman" << YAML::Value << YAML::Flow << YAML::BeginMap;
  kv(out, "process_noise_mm_s2", num(o.kalman.process_noise_mm_s2));
  kv(out, "measurement_noise_mm", num(o.kalman.measurement_noise_mm));
  kv(out, "initial_velocity_std_mm_s", num(o.kalman.initial_velocity_std_mm_s));
  kv(out, "output_process_noise_mm_s2", num(o.kalman.output_process_noise_mm_s2));
  out << YAML::EndMap;
  // The skeleton's bones by name, as a user writes them; any other list as pairs.
  if (o.bones == tracking::panoptic15_bones()) {
    kv(out, "bones", "skeleton");
  } else {
    out << YAML::Key << "bones" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const auto& [a, b] : o.bones)
      out << YAML::Flow << YAML::BeginSeq << a << b << YAML::EndSeq;
    out << YAML::EndSeq;
  }
  kv(out, "bone_tolerance", num(o.bone_tolerance));
  kv(out, "bone_outlier_weight", num(o.bone_outlier_weight));
  kv(out, "bone_warmup_hits", o.bone_warmup_hits);
  kv(out, "agreement_mm", num(o.agreement_mm));
  kv(out, "confidence_time_constant_s", num(o.confidence_time_constant_s));
  out << YAML::Key << "appearance" << YAML::Value << YAML::Flow << YAML::BeginMap;
  kv(out, "enabled", o.appearance.enabled);
  kv(out, "weight_mm", num(o.appearance.weight_mm));
  kv(out, "gate", num(o.appearance.gate));
  kv(out, "min_bones", o.appearance.min_bones);
  kv(out, "window", num(o.appearance.window));
  out << YAML::EndMap;
  out << YAML::EndMap;
}

}  // namespace

std::string to_yaml(const RigConfig& rig) {
  YAML::Emitter out;
  out << YAML::Comment("resolved from " + rig.source_file + " (lengths in mm)") << YAML::Newline;
  out << YAML::BeginMap;
  out << YAML::Key << "rig" << YAML::Value << YAML::BeginMap;
  kv(out, "name", rig.name);
  kv(out, "units", "mm");
  kv(out, "axes", rig.axes);
  out << YAML::EndMap;

  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : rig.cameras) {
    out << YAML::BeginMap;
    kv(out, "name", c.name);
    out << YAML::Key << "source" << YAML::Value;
    emit_source(out, c.source);
    out << YAML::Key << "calibration" << YAML::Value;
    calib::emit_inline_calibration(out, c.calibration);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  const SyncConfig& s = rig.sync;
  out << YAML::Key << "sync" << YAML::Value << YAML::BeginMap;
  kv(out, "tolerance_ms", num(s.tolerance_ms));
  kv(out, "match", s.match == SyncMatch::kTrigger ? "trigger" : "timestamp");
  kv(out, "use_device_timestamps", s.use_device_timestamps);
  kv(out, "incomplete", s.incomplete == IncompletePolicy::kPartial ? "partial" : "drop");
  kv(out, "ring_size", s.ring_size);
  kv(out, "ring_policy", to_string(s.ring_policy));
  kv(out, "max_wait_ms", num(s.max_wait_ms));
  out << YAML::EndMap;

  if (rig.inference.enabled) {
    const InferenceConfig& i = rig.inference;
    out << YAML::Key << "inference" << YAML::Value << YAML::BeginMap;
    kv(out, "model_config", i.model_config);
    kv(out, "checkpoint", i.checkpoint);
    kv(out, "device", i.device);
    kv(out, "precision", i.precision);
    kv(out, "score_threshold", num(i.score_threshold));
    kv(out, "threads", i.threads);
    out << YAML::EndMap;
  }

  out << YAML::Key << "tracking" << YAML::Value;
  emit_tracking(out, rig.tracking);

  const TransportConfig& t = rig.transport;
  out << YAML::Key << "transport" << YAML::Value << YAML::BeginMap;
  kv(out, "domain", t.domain);
  out << YAML::Key << "topics" << YAML::Value << YAML::BeginMap;
  kv(out, "poses", t.pose_topic);
  kv(out, "skeleton", t.skeleton_topic);
  kv(out, "status", t.status_topic);
  kv(out, "preview", t.preview_topic);
  kv(out, "frames", t.frames_topic);
  out << YAML::EndMap;
  kv(out, "ros2_compatible", t.ros2_compatible);
  out << YAML::Key << "qos" << YAML::Value << YAML::BeginMap;
  kv(out, "reliability", to_string(t.qos.reliability));
  kv(out, "history_depth", t.qos.history_depth);
  kv(out, "deadline_ms", num(t.qos.deadline_ms));
  kv(out, "liveliness_ms", num(t.qos.liveliness_ms));
  out << YAML::EndMap;
  if (!t.cyclonedds_xml.empty()) kv(out, "cyclonedds_xml", t.cyclonedds_xml);
  kv(out, "publish_timeout_ms", num(t.publish_timeout_ms));
  kv(out, "allow_redundant_publishers", t.allow_redundant_publishers);
  out << YAML::EndMap;

  const ServiceConfig& v = rig.service;
  out << YAML::Key << "service" << YAML::Value << YAML::BeginMap;
  kv(out, "role", to_string(v.role));
  out << YAML::Key << "frames" << YAML::Value << YAML::BeginMap;
  kv(out, "encoding", v.frames.encoding == FrameEncoding::kRaw ? "raw" : "jpeg");
  kv(out, "jpeg_quality", v.frames.jpeg_quality);
  out << YAML::EndMap;
  kv(out, "log_level", v.log_level);
  kv(out, "watchdog_s", num(v.watchdog_s));
  kv(out, "metrics_interval_s", num(v.metrics_interval_s));
  out << YAML::Key << "preview" << YAML::Value << YAML::BeginMap;
  kv(out, "enabled", v.preview.enabled);
  kv(out, "rate_hz", num(v.preview.rate_hz));
  kv(out, "width", v.preview.width);
  kv(out, "quality", v.preview.quality);
  out << YAML::EndMap;
  out << YAML::Key << "http" << YAML::Value << YAML::BeginMap;
  kv(out, "listen", v.http_listen);
  out << YAML::EndMap;
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mvpd::config
