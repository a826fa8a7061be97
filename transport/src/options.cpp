#include "mvpd/transport/options.hpp"

#include <cmath>
#include <string>

namespace mvpd::transport {

const char* const kLoopbackXml =
    "<CycloneDDS><Domain id=\"any\">"
    "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>";

Result<Reliability> parse_reliability(std::string_view word) {
  if (word == "best_effort" || word == "best-effort") return Reliability::kBestEffort;
  if (word == "reliable") return Reliability::kReliable;
  return make_error(ErrorCode::kInvalidInput, "unknown reliability '" + std::string(word) +
                                                  "' (expected best_effort or reliable)");
}

const char* to_string(Reliability reliability) {
  return reliability == Reliability::kReliable ? "reliable" : "best_effort";
}

namespace {

// DDS topic names: letters, digits, '_', '/', '-' ; not empty, no leading digit or '/'.
Status check_topic(const char* field, const std::string& name) {
  auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::kInvalidInput,
                      std::string("transport.") + field + ": '" + name + "' " + why);
  };
  if (name.empty()) return bad("is empty");
  if (name.size() > 200) return bad("is longer than 200 characters");
  if (name.front() == '/' || name.back() == '/') return bad("must not start or end with '/'");
  if (name.front() >= '0' && name.front() <= '9') return bad("must not start with a digit");
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '/' || c == '-';
    if (!ok) return bad(std::string("contains '") + c + "' (allowed: letters, digits, _ - /)");
  }
  if (name.find("//") != std::string::npos) return bad("contains '//'");
  return {};
}

Status check_ms(const char* field, double value, bool zero_ok, double max) {
  if (!std::isfinite(value) || value < 0 || (!zero_ok && value == 0) || value > max) {
    return make_error(ErrorCode::kInvalidInput,
                      std::string("transport.") + field + ": " + std::to_string(value) +
                          " ms is out of range (" + (zero_ok ? "0" : ">0") + ".." +
                          std::to_string(static_cast<long long>(max)) + " ms)");
  }
  return {};
}

}  // namespace

Status validate(const Options& o) {
  if (o.domain < 0 || o.domain > kMaxDomainId) {
    return make_error(ErrorCode::kInvalidInput, "transport.domain: " + std::to_string(o.domain) +
                                                    " is out of range 0.." +
                                                    std::to_string(kMaxDomainId));
  }
  MVPD_TRY(check_topic("pose_topic", o.pose_topic));
  MVPD_TRY(check_topic("skeleton_topic", o.skeleton_topic));
  MVPD_TRY(check_topic("status_topic", o.status_topic));
  MVPD_TRY(check_topic("preview_topic", o.preview_topic));
  MVPD_TRY(check_topic("frames_topic", o.frames_topic));
  for (const std::string* other :
       {&o.pose_topic, &o.skeleton_topic, &o.status_topic, &o.preview_topic}) {
    if (o.frames_topic == *other)
      return make_error(ErrorCode::kInvalidInput,
                        "transport.frames_topic: '" + o.frames_topic +
                            "' is also the pose, skeleton, status or preview topic (it must "
                            "differ)");
  }
  if (o.pose_topic == o.skeleton_topic || o.pose_topic == o.status_topic ||
      o.skeleton_topic == o.status_topic) {
    return make_error(ErrorCode::kInvalidInput,
                      "transport: pose_topic, skeleton_topic and status_topic must differ");
  }
  if (o.preview_topic == o.pose_topic || o.preview_topic == o.skeleton_topic ||
      o.preview_topic == o.status_topic) {
    return make_error(ErrorCode::kInvalidInput,
                      "transport.preview_topic: '" + o.preview_topic +
                          "' is also the pose, skeleton or status topic (it must differ)");
  }
  if (o.qos.history_depth < 1 || o.qos.history_depth > kMaxHistoryDepth) {
    return make_error(ErrorCode::kInvalidInput,
                      "transport.qos.history_depth: " + std::to_string(o.qos.history_depth) +
                          " is out of range 1.." + std::to_string(kMaxHistoryDepth));
  }
  constexpr double kDay = 86400e3;
  MVPD_TRY(check_ms("qos.deadline_ms", o.qos.deadline_ms, true, kDay));
  MVPD_TRY(check_ms("qos.liveliness_ms", o.qos.liveliness_ms, true, kDay));
  MVPD_TRY(check_ms("publish_timeout_ms", o.publish_timeout_ms, false, kMaxPublishTimeoutMs));
  return {};
}

std::string dds_topic_name(const Options& options, const std::string& topic) {
  return options.ros2_compatible ? "rt/" + topic : topic;
}

}  // namespace mvpd::transport
