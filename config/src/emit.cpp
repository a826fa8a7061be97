#include <yaml-cpp/yaml.h>

#include "mvpd/calibration/yaml_io.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/config/yaml/reader.hpp"

namespace mvpd::config {
namespace {

YAML::Node num(double v) {
  return YAML::Node(format_double(v));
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
  kv(out, "incomplete", "drop");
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

  const TransportConfig& t = rig.transport;
  out << YAML::Key << "transport" << YAML::Value << YAML::BeginMap;
  kv(out, "domain", t.domain);
  out << YAML::Key << "topics" << YAML::Value << YAML::BeginMap;
  kv(out, "poses", t.pose_topic);
  kv(out, "skeleton", t.skeleton_topic);
  kv(out, "status", t.status_topic);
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
  out << YAML::EndMap;

  const ServiceConfig& v = rig.service;
  out << YAML::Key << "service" << YAML::Value << YAML::BeginMap;
  kv(out, "log_level", v.log_level);
  kv(out, "watchdog_s", num(v.watchdog_s));
  kv(out, "metrics_interval_s", num(v.metrics_interval_s));
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mvpd::config
