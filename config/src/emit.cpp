#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>

#include "mvpd/base/yaml/reader.hpp"
#include "mvpd/calibration/yaml_io.hpp"
#include "mvpd/config/load.hpp"
#include "schema.hpp"

namespace mvpd::config {
namespace {

YAML::Node num(double v) {
  return schema::emit_number(v);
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
  schema::source_table().emit_fields(out, s);
  out << YAML::EndMap;
}

}  // namespace

std::string to_yaml(const RigConfig& rig) {
  YAML::Emitter out;
  out << YAML::Comment("resolved from " + rig.source_file + " (lengths in mm)") << YAML::Newline;
  out << YAML::BeginMap;
  out << YAML::Key << "rig" << YAML::Value << YAML::BeginMap;
  schema::rig_table().emit_fields(out, rig);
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

  // The sections declared in schema.cpp.
  out << YAML::Key << "sync" << YAML::Value << YAML::BeginMap;
  schema::sync_table().emit_fields(out, rig.sync);
  out << YAML::EndMap;
  if (rig.inference.enabled) {
    out << YAML::Key << "inference" << YAML::Value << YAML::BeginMap;
    schema::inference_table().emit_fields(out, rig.inference);
    out << YAML::EndMap;
  }
  out << YAML::Key << "tracking" << YAML::Value << YAML::BeginMap;
  schema::tracking_table().emit_fields(out, rig.tracking);
  out << YAML::EndMap;
  out << YAML::Key << "transport" << YAML::Value << YAML::BeginMap;
  schema::transport_table().emit_fields(out, rig.transport);
  out << YAML::EndMap;
  out << YAML::Key << "service" << YAML::Value << YAML::BeginMap;
  schema::service_table().emit_fields(out, rig.service);
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mvpd::config
