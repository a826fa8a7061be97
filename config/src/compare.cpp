#include "mvpd/config/compare.hpp"

#include <set>
#include <utility>

#include "schema.hpp"

namespace mvpd::config {
namespace {

constexpr const char* kCameras = schema::kCamerasGroup;
constexpr const char* kRigName = schema::kRigNameGroup;

// Walks the fields of two configurations side by side. Each field() call classifies one field
// of one struct; `seen` records (struct, field) so that the completeness test can count them.
// The sections declared in schema.cpp are walked by their tables; the rig, its cameras and
// their sources here.
class Walker {
 public:
  explicit Walker(RigDiff* diff, std::set<std::pair<std::string, std::string>>* seen)
      : diff_(diff), seen_(seen), sink_{diff, seen} {}

  template <typename T>
  void field(const char* type, const std::string& prefix, const char* name, const T& a, const T& b,
             Reload reload, const char* group) {
    sink_.field(type, prefix, name, a == b, reload, group);
  }

  void rig(const RigConfig& a, const RigConfig& b) {
    const char* T = "RigConfig";
    field(T, "", "source_file", a.source_file, b.source_file, Reload::kIgnored, "");
    schema::rig_table().compare(sink_, "", a, b);
    if (seen_ != nullptr) seen_->emplace(T, "cameras");
    if (a.cameras.size() != b.cameras.size()) {
      if (diff_ != nullptr) diff_->changes.push_back({"cameras", Reload::kRestart, kCameras});
    }
    for (std::size_t i = 0; i < a.cameras.size() && i < b.cameras.size(); ++i) {
      camera("cameras[" + std::to_string(i) + "].", a.cameras[i], b.cameras[i]);
    }
    schema::sync_table().compare(sink_, "sync.", a.sync, b.sync);
    schema::inference_table().compare(sink_, "inference.", a.inference, b.inference);
    schema::tracking_table().compare(sink_, "tracking.", a.tracking, b.tracking);
    schema::transport_table().compare(sink_, "transport.", a.transport, b.transport);
    schema::service_table().compare(sink_, "service.", a.service, b.service);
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
      schema::v4l2_table().compare(sink_, p, *x, *b.v4l2());
    } else if (const auto* x = a.gige()) {
      schema::gige_table().compare(sink_, p, *x, *b.gige());
    } else if (const auto* x = a.replay()) {
      schema::replay_table().compare(sink_, p, *x, *b.replay());
    } else if (const auto* x = a.synthetic()) {
      schema::synthetic_table().compare(sink_, p, *x, *b.synthetic());
    } else if (const auto* x = a.dds()) {
      schema::dds_table().compare(sink_, p, *x, *b.dds());
    }
    schema::source_table().compare(sink_, p, a, b);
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

  RigDiff* diff_;
  std::set<std::pair<std::string, std::string>>* seen_;
  schema::CompareSink sink_;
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

void take_hot(RigConfig& running, const RigConfig& now) {
  schema::rig_table().take_hot(running, now);
  schema::sync_table().take_hot(running.sync, now.sync);
  schema::inference_table().take_hot(running.inference, now.inference);
  schema::tracking_table().take_hot(running.tracking, now.tracking);
  schema::transport_table().take_hot(running.transport, now.transport);
  schema::service_table().take_hot(running.service, now.service);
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
