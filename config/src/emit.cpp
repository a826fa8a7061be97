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
    schema::v4l2_table().emit_fields(out, *v);
  } else if (const auto* g = s.gige()) {
    schema::gige_table().emit_fields(out, *g);
  } else if (const auto* r = s.replay()) {
    schema::replay_table().emit_fields(out, *r);
  } else if (const auto* y = s.synthetic()) {
    schema::synthetic_table().emit_fields(out, *y);
  } else if (const auto* d = s.dds()) {
    schema::dds_table().emit_fields(out, *d);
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
