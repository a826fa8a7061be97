#include "mvpd/config/load.hpp"

#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <set>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/yaml/reader.hpp"
#include "mvpd/calibration/import.hpp"
#include "mvpd/calibration/yaml_io.hpp"
#include "schema.hpp"

namespace mvpd::config {
namespace fs = std::filesystem;

const char* to_string(SourceType type) {
  switch (type) {
    case SourceType::kV4l2:
      return "v4l2";
    case SourceType::kGige:
      return "gige";
    case SourceType::kReplay:
      return "replay";
    case SourceType::kSynthetic:
      return "synthetic";
    case SourceType::kDds:
      return "dds";
  }
  return "?";
}
const char* to_string(ServiceRole role) {
  switch (role) {
    case ServiceRole::kAll:
      return "all";
    case ServiceRole::kCapture:
      return "capture";
    case ServiceRole::kInference:
      return "inference";
  }
  return "?";
}
const char* to_string(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::kFreeRun:
      return "free-run";
    case TriggerMode::kSoftware:
      return "software";
    case TriggerMode::kHardware:
      return "hardware";
  }
  return "?";
}
const char* to_string(RingPolicy policy) {
  return policy == RingPolicy::kKeepNewest ? "latest" : "lossless";
}
const char* to_string(Reliability reliability) {
  return reliability == Reliability::kBestEffort ? "best-effort" : "reliable";
}

namespace {

const std::vector<std::string> kTopKeys = {"rig",      "cameras",   "sync",   "inference",
                                           "tracking", "transport", "service"};
const std::vector<std::string> kCameraKeys = {"name", "source", "calibration"};
const std::vector<std::string> kCalibrationRefKeys = {"file", "camera", "format"};

class Loader {
 public:
  Loader(const std::string& path, Diagnostics& diagnostics, const LoadOptions& options)
      : reader_(path, diagnostics), diagnostics_(diagnostics), options_(options) {
    std::error_code ec;
    const fs::path abs = fs::absolute(path, ec);
    rig_.source_file = ec ? path : abs.lexically_normal().string();
    base_dir_ = fs::path(rig_.source_file).parent_path();
  }

  Result<RigConfig> load() {
    auto root = reader_.load_file();
    if (!root) return diagnostics_.to_error();
    if (root->IsNull()) {
      reader_.error(*root, "the file is empty; a rig needs at least 'cameras'");
      return diagnostics_.to_error();
    }
    if (!reader_.expect_map(*root, "the rig file")) return diagnostics_.to_error();
    reader_.check_keys(*root, kTopKeys, "the rig file");
    parse_rig((*root)["rig"]);
    if (!(*root)["cameras"]) {
      reader_.error(*root, "the rig file has no 'cameras' list");
    } else {
      parse_cameras((*root)["cameras"]);
    }
    if ((*root)["sync"]) parse_sync((*root)["sync"]);
    if ((*root)["inference"]) parse_inference((*root)["inference"], (*root)["cameras"]);
    if ((*root)["tracking"]) parse_tracking((*root)["tracking"]);
    if ((*root)["transport"]) parse_transport((*root)["transport"]);
    if ((*root)["service"]) parse_service((*root)["service"]);
    check_role(*root);
    if (diagnostics_.empty()) check_frame_buffers((*root)["cameras"]);
    if (!diagnostics_.empty()) return diagnostics_.to_error();
    return std::move(rig_);
  }

  // The frame buffers the capture pipeline allocates up front for this rig must fit the
  // machine's memory. Each camera gets a pool of (synchronizer queue 16 + ring slots + one per
  // camera thread's outbox + 4) frames (capture/pipeline.cpp), so the total grows with the square
  // of the camera count: 10,000 cameras of 640x360 would pin 7 TB. Counted at 3 bytes a pixel.
  void check_frame_buffers(const YAML::Node& cameras_node) {
    const std::uint64_t n = rig_.cameras.size();
    const std::uint64_t frames =
        16 + static_cast<std::uint64_t>(std::max(1, rig_.sync.ring_size)) + n + 4;
    long double bytes = 0;
    for (const CameraConfig& c : rig_.cameras) {
      const long double w = c.source.width > 0 ? c.source.width : c.calibration.width;
      const long double h = c.source.height > 0 ? c.source.height : c.calibration.height;
      bytes += w * h * 3 * static_cast<long double>(frames);
    }
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0) return;
    const long double memory = static_cast<long double>(pages) * static_cast<long double>(page);
    if (bytes <= memory) return;
    char text[256];
    std::snprintf(text, sizeof text,
                  "the rig's frame buffers would take %.1f GiB (%llu cameras, %llu frames each), "
                  "more than this machine's %.1f GiB of memory",
                  static_cast<double>(bytes / (1024.0L * 1024 * 1024)),
                  static_cast<unsigned long long>(n), static_cast<unsigned long long>(frames),
                  static_cast<double>(memory / (1024.0L * 1024 * 1024)));
    reader_.error(cameras_node, text);
  }

 private:
  std::string resolve_path(const std::string& p) const {
    if (p.empty()) return p;
    fs::path path(p);
    if (path.is_relative()) path = base_dir_ / path;
    return path.lexically_normal().string();
  }

  // A path that must exist; recorded as a problem at `node` otherwise.
  // The path must name a regular file within the size limit of its kind (base/input_file.hpp):
  // a directory, FIFO or device (/dev/zero) is refused here, before any reader opens it.
  std::optional<std::string> existing_file(const YAML::Node& node, const std::string& what,
                                           InputLimits kind) {
    auto s = reader_.string(node, what);
    if (!s) return std::nullopt;
    const std::string path = resolve_path(*s);
    Status usable = check_input_file(path, kind);
    if (!usable.ok()) {
      if (usable.error().code == ErrorCode::kNotFound) {
        reader_.error(node, what + ": file '" + path + "' does not exist");
      } else {
        std::string problem = usable.error().message;
        if (problem.rfind(path + ": ", 0) == 0) problem.erase(0, path.size() + 2);
        reader_.error(node, what + ": file '" + path + "' " + problem);
      }
      return std::nullopt;
    }
    return path;
  }

  void parse_rig(const YAML::Node& node) {
    rig_.name = fs::path(rig_.source_file).stem().string();
    if (!node) return;
    schema::ReadContext ctx = context();
    schema::rig_table().read_map(ctx, node, "rig", rig_);
  }

  double unit_to_mm() const { return rig_.units == "m" ? 1000.0 : 1.0; }

  void parse_cameras(const YAML::Node& node) {
    if (!reader_.expect_sequence(node, "cameras")) return;
    if (node.size() == 0) {
      reader_.error(node, "cameras must list at least one camera");
      return;
    }
    if (node.size() > kMaxCameras) {
      // Refused before any camera is parsed: ten thousand cameras would each get a ring, a
      // thread and a calibration before anything else could say no.
      reader_.error(node, "cameras lists " + std::to_string(node.size()) +
                              " cameras, more than the " + std::to_string(kMaxCameras) +
                              " a rig may have");
      return;
    }
    std::map<std::string, YAML::Mark> names;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const YAML::Node c = node[i];
      const std::string where = "cameras[" + std::to_string(i) + "]";
      if (!reader_.expect_map(c, where)) continue;
      reader_.check_keys(c, kCameraKeys, where);
      CameraConfig cam;
      if (!c["name"]) {
        reader_.error(c, where + " has no 'name'");
      } else if (auto s = reader_.string(c["name"], where + ".name")) {
        static const std::regex kName("[A-Za-z0-9_.-]{1,64}");
        if (!std::regex_match(*s, kName)) {
          reader_.error(c["name"],
                        where + ".name '" + *s + "' must be 1-64 letters, digits, '_', '.' or '-'");
        } else if (auto it = names.find(*s); it != names.end()) {
          reader_.error(c["name"], "duplicate camera name '" + *s + "' (first used on line " +
                                       std::to_string(it->second.line + 1) + ")");
        } else {
          names.emplace(*s, c["name"].Mark());
        }
        cam.name = *s;
      }
      const std::string label = cam.name.empty() ? where : "camera '" + cam.name + "'";
      cam.calibration.name = cam.name;
      calibration_ok_ = false;
      if (!c["calibration"]) {
        reader_.error(c, label + " has no calibration (inline K, dist, R, t or {file, camera})");
      } else {
        parse_calibration(c["calibration"], label, cam);
      }
      if (!c["source"]) {
        reader_.error(c, label + " has no 'source'");
      } else {
        parse_source(c["source"], label, cam);
      }
      rig_.cameras.push_back(std::move(cam));
    }
  }

  void parse_calibration(const YAML::Node& node, const std::string& label, CameraConfig& cam) {
    if (!reader_.expect_map(node, label + " calibration")) return;
    if (!node["file"]) {
      calib::Camera parsed = cam.calibration;
      parsed.name = cam.name.empty() ? "calibration" : cam.name;
      const std::size_t before = diagnostics_.size();
      calib::parse_inline_calibration(node, reader_.file(), unit_to_mm(), parsed, diagnostics_);
      parsed.name = cam.name;
      if (diagnostics_.size() == before) {
        cam.calibration = parsed;
        calibration_ok_ = true;
      }
      return;
    }
    reader_.check_keys(node, kCalibrationRefKeys, label + " calibration");
    auto file = existing_file(node["file"], label + " calibration.file", calib::kCalibrationInput);
    std::string wanted = cam.name;
    if (node["camera"]) {
      if (auto s = reader_.string(node["camera"], label + " calibration.camera")) wanted = *s;
    }
    std::string format = "auto";
    if (node["format"]) {
      if (auto s = reader_.choice(node["format"], label + " calibration.format",
                                  {"auto", "rig", "panoptic", "shelf", "campus", "opencv"})) {
        format = *s;
      }
    }
    if (!file) return;
    if (format == "auto") {
      const std::string ext = fs::path(*file).extension().string();
      format = ext == ".json" ? "panoptic" : "rig";
      if (format == "rig") {
        // OpenCV FileStorage files announce themselves on their first line.
        char head[6] = {0};
        if (auto f = open_input_file(*file, calib::kCalibrationInput); f.ok()) {
          const ssize_t n = ::read(f->fd.get(), head, 5);
          head[n > 0 ? n : 0] = '\0';
        }
        if (std::string(head) == "%YAML") format = "opencv";
      }
    }
    Result<std::vector<calib::Camera>> loaded = std::vector<calib::Camera>{};
    if (format == "panoptic") {
      loaded = calib::import_panoptic(*file, {wanted});
    } else if (format == "shelf" || format == "campus") {
      const int* size = format == "shelf" ? calib::kShelfImageSize : calib::kCampusImageSize;
      loaded = calib::import_voxelpose(*file, size[0], size[1], "");
    } else if (format == "opencv") {
      auto one = calib::import_opencv(*file, wanted, 1.0);
      if (one.ok())
        loaded = std::vector<calib::Camera>{one.value()};
      else
        loaded = one.error();
    } else {
      loaded = calib::load_rig_cameras(*file);
    }
    if (!loaded.ok()) {
      reader_.error(node["file"], label + " calibration: " + loaded.error().message);
      return;
    }
    for (const calib::Camera& c : loaded.value()) {
      if (c.name == wanted) {
        cam.calibration = c;
        cam.calibration.name = cam.name;
        calibration_ok_ = true;
        return;
      }
    }
    reader_.error(node["camera"] ? node["camera"] : node["file"],
                  label + " calibration: '" + *file + "' has no camera named '" + wanted + "'");
  }

  void parse_source(const YAML::Node& node, const std::string& label, CameraConfig& cam) {
    const std::string where = label + " source";
    if (!reader_.expect_map(node, where)) return;
    SourceConfig& s = cam.source;
    if (!node["type"]) {
      reader_.error(node, where + " has no 'type' (v4l2, gige, replay, synthetic or dds)");
      return;
    }
    auto type = reader_.choice(node["type"], where + ".type",
                               {"v4l2", "gige", "replay", "synthetic", "dds"});
    if (!type) return;
    if (*type == "v4l2") {
      s.device = capture::V4l2Options{};
    } else if (*type == "gige") {
      s.device = capture::GigeOptions{};
    } else if (*type == "replay") {
      s.device = capture::ReplayOptions{};
    } else if (*type == "dds") {
      s.device = capture::DdsOptions{};
    } else {
      s.device = capture::SyntheticOptions{};
    }
    // The fields every type has, then the type's own (schema.cpp, with a gige camera's one
    // address), then the rules that involve the rest of the rig.
    schema::ReadContext ctx = context();
    std::vector<std::string> allowed = {"type"};
    for (const auto& k : schema::source_table().keys()) allowed.push_back(k);
    auto own = [&](const auto& table, auto& options) {
      for (const auto& k : table.keys()) allowed.push_back(k);
      reader_.check_keys(node, allowed, where + " (type " + *type + ")");
      schema::source_table().read_fields(ctx, node, where + ".", s);
      table.read_fields(ctx, node, where + ".", options);
    };
    if (auto* v = std::get_if<capture::V4l2Options>(&s.device)) {
      own(schema::v4l2_table(), *v);
      if (s.trigger == TriggerMode::kSoftware)
        reader_.error(node["trigger"], where + ": V4L2 cameras cannot be software-triggered");
    } else if (auto* g = std::get_if<capture::GigeOptions>(&s.device)) {
      own(schema::gige_table(), *g);
    } else if (auto* r = std::get_if<capture::ReplayOptions>(&s.device)) {
      own(schema::replay_table(), *r);
      if (r->camera.empty()) r->camera = cam.name;
    } else if (auto* y = std::get_if<capture::SyntheticOptions>(&s.device)) {
      own(schema::synthetic_table(), *y);
    } else if (auto* d = std::get_if<capture::DdsOptions>(&s.device)) {
      own(schema::dds_table(), *d);
      if (!d->rig.empty() && !d->camera.empty()) {
        const std::string key = d->rig + "/" + d->camera;
        for (const auto& [other, other_label] : dds_sources_) {
          if (other == key)
            reader_.error(node, where + " receives rig '" + d->rig + "' camera '" + d->camera +
                                    "', as " + other_label + " does already");
        }
        dds_sources_.emplace_back(key, label);
        dds_nodes_.push_back(node);
      }
      if (s.trigger != TriggerMode::kFreeRun)
        reader_.error(node["trigger"], where +
                                           ": a dds camera is triggered on its capture node, "
                                           "not here (leave 'trigger' out)");
    }
    // A source running at another size than the calibration would silently break projection.
    const calib::Camera& c = cam.calibration;
    if (c.width > 0 && s.width == 0) s.width = c.width;
    if (c.height > 0 && s.height == 0) s.height = c.height;
    if (c.width == 0 && s.width > 0) cam.calibration.width = s.width;
    if (c.height == 0 && s.height > 0) cam.calibration.height = s.height;
    if (c.width > 0 && (s.width != c.width || s.height != c.height)) {
      reader_.error(node, where + " is " + std::to_string(s.width) + "x" +
                              std::to_string(s.height) + " but the camera was calibrated at " +
                              std::to_string(c.width) + "x" + std::to_string(c.height));
    }
    if (calibration_ok_ && cam.calibration.width == 0) {
      reader_.error(node, where +
                              ": the image size is unknown (give width and height in the "
                              "source or the calibration)");
    }
  }

  // The sections declared in schema.cpp: their keys, reads and checks come from the tables.
  schema::ReadContext context() {
    return schema::ReadContext{reader_,
                               [this](const std::string& p) { return resolve_path(p); },
                               [this](const YAML::Node& node, const std::string& what,
                                      InputLimits kind) { return existing_file(node, what, kind); },
                               nullptr,
                               nullptr,
                               ""};
  }

  void parse_sync(const YAML::Node& node) {
    schema::ReadContext ctx = context();
    schema::sync_table().read_map(ctx, node, "sync", rig_.sync);
  }

  void parse_inference(const YAML::Node& node, const YAML::Node& cameras_node) {
    schema::ReadContext ctx = context();
    ctx.model_config_read = [&](const YAML::Node& at, const std::string& path) {
      if (!options_.model_views) return;
      // The caller reads the model file (inference owns its format); config only checks that
      // the rig fits it, at the place a user would fix.
      Result<int> views = options_.model_views(path);
      if (!views.ok()) {
        reader_.error(at, "inference.model_config: " + views.error().message);
        return;
      }
      rig_.inference.model_views = *views;
      const int cameras = static_cast<int>(rig_.cameras.size());
      if (cameras > 0 && cameras != *views) {
        reader_.error(cameras_node, "the rig has " + std::to_string(cameras) +
                                        " cameras but the model in '" + path + "' takes " +
                                        std::to_string(*views) + " views");
      }
    };
    if (!reader_.expect_map(node, "inference")) return;
    rig_.inference.enabled = true;
    reader_.check_keys(node, schema::inference_table().keys(), "inference");
    schema::inference_table().read_fields(ctx, node, "inference.", rig_.inference);
  }

  // Types are checked by the table (YamlReader); ranges only by the tracker's option_problems(),
  // the one statement of what the tracker accepts, each problem placed at the key it names.
  void parse_tracking(const YAML::Node& node) {
    // Field key (as option_problems() names it) -> the node it was read from.
    std::map<std::string, YAML::Node> at;
    schema::ReadContext ctx = context();
    ctx.placed = &at;
    if (!schema::tracking_table().read_map(ctx, node, "tracking", rig_.tracking)) return;
    for (const auto& p : tracking::option_problems(rig_.tracking.options)) {
      const YAML::Node* where = &node;
      auto placed = [&](const std::string& field) {
        auto it = at.find(field);
        if (it == at.end()) return false;
        where = &it->second;
        return true;
      };
      // A problem of a field left at its default lies in the field it is compared with.
      if (!placed(p.field)) {
        if (p.field == "confirm_window") {
          placed("confirm_hits");
        } else if (p.field == "delete_s") {
          placed("coast_s");
        } else if (p.field.rfind("bones[", 0) == 0 && !placed("bones")) {
          placed("num_joints");
        } else if (p.field == "appearance.enabled" || p.field == "appearance.min_bones") {
          placed("bones") || placed("appearance.enabled") || placed("appearance.min_bones");
        }
      }
      // "gate_mm must be > 0 (got -5)" -> "tracking.gate_mm: must be > 0 (got -5)".
      std::string message = p.message;
      if (message.rfind(p.field + " ", 0) == 0) message.erase(0, p.field.size() + 1);
      reader_.error(*where, "tracking." + p.field + ": " + message);
    }
  }

  void parse_transport(const YAML::Node& node) {
    schema::ReadContext ctx = context();
    schema::transport_table().read_map(ctx, node, "transport", rig_.transport);
  }

  void parse_service(const YAML::Node& node) {
    schema::ReadContext ctx = context();
    schema::service_table().read_map(ctx, node, "service", rig_.service);
  }

  // service.role against the rest of the file: a capture node publishes its own cameras only,
  // an inference node needs a model.
  void check_role(const YAML::Node& root) {
    const ServiceRole role = rig_.service.role;
    const YAML::Node role_node = root["service"] ? root["service"]["role"] : YAML::Node();
    if (role == ServiceRole::kCapture) {
      for (std::size_t i = 0; i < dds_nodes_.size(); ++i)
        reader_.error(dds_nodes_[i], dds_sources_[i].second +
                                         " source is of type dds, but service.role is capture: "
                                         "a capture node publishes its own cameras only");
    }
    if (role == ServiceRole::kInference && !root["inference"])
      reader_.error(role_node ? role_node : root,
                    "service.role is inference but the rig has no 'inference' section");
  }

  YamlReader reader_;
  Diagnostics& diagnostics_;
  std::vector<std::pair<std::string, std::string>> dds_sources_;  // "rig/camera", camera label
  std::vector<YAML::Node> dds_nodes_;
  const LoadOptions& options_;
  RigConfig rig_;
  fs::path base_dir_;
  bool calibration_ok_ = false;  // of the camera being parsed; avoids cascaded messages
};

}  // namespace

Result<RigConfig> load_rig_config(const std::string& path, Diagnostics& diagnostics,
                                  const LoadOptions& options) {
  try {
    return Loader(path, diagnostics, options).load();
  } catch (const std::exception& e) {
    // yaml-cpp throws on some pathological inputs even after a successful parse (e.g. deep
    // recursion in conversions); never let that escape as a crash.
    diagnostics.add(path, 0, 0, std::string("cannot read the rig file: ") + e.what());
    return diagnostics.to_error();
  }
}

std::string summary(const RigConfig& rig) {
  std::map<std::string, int> kinds;
  for (const auto& c : rig.cameras) kinds[to_string(c.source.type())]++;
  std::string k;
  for (const auto& [name, n] : kinds) k += (k.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  std::string s = rig.source_file + ": OK: rig '" + rig.name + "', " +
                  std::to_string(rig.cameras.size()) + " camera" +
                  (rig.cameras.size() == 1 ? "" : "s") + " (" + k + ")";
  if (rig.inference.enabled && rig.inference.model_views > 0) {
    s += ", model " + std::to_string(rig.inference.model_views) + " views on " +
         rig.inference.device;
  } else if (rig.inference.enabled) {
    s += ", model on " + rig.inference.device;
  } else {
    s += ", no inference";
  }
  s += ", DDS domain " + std::to_string(rig.transport.domain);
  return s;
}

}  // namespace mvpd::config
