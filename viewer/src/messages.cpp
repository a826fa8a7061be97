#include "mvpd/viewer/messages.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace mvpd::viewer {
namespace {

// A JSON number with `decimals` places, or null (JSON has no NaN or infinity).
void append_number(std::string& s, float v, int decimals) {
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  fmt::format_to(std::back_inserter(s), "{:.{}f}", v, decimals);
}

}  // namespace

std::string frame_json(const transport::PoseFrame& f, std::int64_t receive_ns) {
  std::string s;
  std::size_t joints = 0;
  for (const auto& p : f.persons) joints += p.joints.size();
  s.reserve(160 + f.persons.size() * 96 + joints * 36);
  fmt::format_to(std::back_inserter(s),
                 "{{\"type\":\"frame\",\"seq\":{},\"stamp_ns\":{},\"publish_ns\":{},"
                 "\"receive_ns\":{},\"skeleton_id\":{},\"persons\":[",
                 f.seq, f.stamp_ns, f.publish_ns, receive_ns, f.skeleton_id);
  for (std::size_t i = 0; i < f.persons.size(); ++i) {
    const auto& p = f.persons[i];
    fmt::format_to(std::back_inserter(s), "{}{{\"id\":{},\"state\":\"{}\",\"score\":", i ? "," : "",
                   p.id, transport::to_string(p.state));
    append_number(s, p.score, 3);
    s += ",\"age_s\":";
    append_number(s, p.age_s, 2);
    s += ",\"joints\":[";
    for (std::size_t j = 0; j < p.joints.size(); ++j) {
      const auto& q = p.joints[j];
      if (j) s += ',';
      append_number(s, q.x, 4);
      s += ',';
      append_number(s, q.y, 4);
      s += ',';
      append_number(s, q.z, 4);
      s += ',';
      append_number(s, q.confidence, 3);
    }
    s += "]}";
  }
  s += "]}";
  return s;
}

std::string skeleton_json(const transport::Skeleton& k) {
  nlohmann::json bones = nlohmann::json::array();
  for (const auto& b : k.bones) bones.push_back({b.joint_a, b.joint_b});
  return nlohmann::json{{"type", "skeleton"},
                        {"skeleton_id", k.skeleton_id},
                        {"name", k.name},
                        {"joint_names", k.joint_names},
                        {"bones", bones}}
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string status_json(const transport::PipelineStatus& s) {
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    cams.push_back({{"name", c.name}, {"fps", c.fps}, {"frames", c.frames}, {"drops", c.drops}});
  }
  // nlohmann writes non-finite floats as null.
  return nlohmann::json{{"type", "status"},
                        {"rig", s.rig},
                        {"stamp_ns", s.stamp_ns},
                        {"state", s.state},
                        {"cameras", cams},
                        {"sync_drops", s.sync_drops},
                        {"inference_fps", s.inference_fps},
                        {"inference_p50_ms", s.inference_p50_ms},
                        {"inference_p99_ms", s.inference_p99_ms},
                        {"frames_published", s.frames_published},
                        {"publish_drops", s.publish_drops}}
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string preview_json(const transport::CameraPreview& p) {
  return nlohmann::json{{"type", "preview"},
                        {"camera", p.camera},
                        {"seq", p.seq},
                        {"stamp_ns", p.stamp_ns},
                        {"width", p.width},
                        {"height", p.height},
                        {"source_width", p.source_width},
                        {"source_height", p.source_height},
                        {"bytes", p.jpeg.size()}}
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace mvpd::viewer
