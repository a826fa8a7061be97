#include "mvpd/config/load.hpp"

#include <arpa/inet.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <set>

#include "mvpd/base/input_file.hpp"
#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/import.hpp"
#include "mvpd/calibration/yaml_io.hpp"
#include "mvpd/config/yaml/reader.hpp"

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
const std::vector<std::string> kRigKeys = {"name", "units", "axes"};
const std::vector<std::string> kCameraKeys = {"name", "source", "calibration"};
const std::vector<std::string> kCommonSourceKeys = {
    "type",        "width",   "height",  "fps",          "pixel_format",
    "exposure_us", "gain_db", "trigger", "trigger_line", "buffers"};
const std::map<std::string, std::vector<std::string>> kSourceKeys = {
    {"v4l2", {"device"}},
    {"gige",
     {"address", "serial", "camera_name", "packet_size", "packet_resend", "offset_x", "offset_y"}},
    {"replay", {"path", "camera", "loop", "realtime"}},
    {"synthetic", {"persons", "seed", "scene", "board", "floor_frames"}},
    {"dds", {"rig", "camera"}},
};
const std::map<std::string, std::vector<std::string>> kPixelFormats = {
    {"v4l2", {"yuyv", "mjpeg", "grey", "rgb24", "nv12"}},
    {"gige", {"mono8", "bayer_rg8", "bayer_gr8", "bayer_bg8", "rgb8"}},
    {"replay", {"rgb24"}},
    {"synthetic", {"rgb24"}},
    {"dds", {"rgb24"}},
};
const std::vector<std::string> kCalibrationRefKeys = {"file", "camera", "format"};
const std::vector<std::string> kSyncKeys = {"tolerance_ms", "match",     "use_device_timestamps",
                                            "incomplete",   "ring_size", "ring_policy",
                                            "max_wait_ms"};
const std::vector<std::string> kInferenceKeys = {"model_config", "checkpoint",      "device",
                                                 "precision",    "score_threshold", "threads"};
const std::vector<std::string> kTransportKeys = {"domain",
                                                 "topics",
                                                 "ros2_compatible",
                                                 "qos",
                                                 "cyclonedds_xml",
                                                 "publish_timeout_ms",
                                                 "allow_redundant_publishers"};
const std::vector<std::string> kTopicKeys = {"poses", "skeleton", "status", "preview", "frames"};
const std::vector<std::string> kQosKeys = {"reliability", "history_depth", "deadline_ms",
                                           "liveliness_ms"};
// The keys of TrackerOptions' fields (docs/tracking.md), plus the config's own `enabled`.
const std::vector<std::string> kTrackingKeys = {"enabled",
                                                "num_joints",
                                                "joint_confidence_threshold",
                                                "nms_distance_mm",
                                                "nms_fuse",
                                                "gate_mm",
                                                "gate_growth_mm_per_s",
                                                "rescue_s",
                                                "new_track_min_score",
                                                "confirm_hits",
                                                "confirm_window",
                                                "coast_s",
                                                "delete_s",
                                                "coast_age_ratio",
                                                "extrapolate_s",
                                                "include_tentative",
                                                "filter",
                                                "one_euro",
                                                "kalman",
                                                "bones",
                                                "bone_tolerance",
                                                "bone_outlier_weight",
                                                "bone_warmup_hits",
                                                "agreement_mm",
                                                "confidence_time_constant_s",
                                                "appearance"};
const std::vector<std::string> kOneEuroKeys = {"min_cutoff_hz", "beta_per_mm", "d_cutoff_hz"};
const std::vector<std::string> kKalmanKeys = {"process_noise_mm_s2", "measurement_noise_mm",
                                              "initial_velocity_std_mm_s",
                                              "output_process_noise_mm_s2"};
const std::vector<std::string> kAppearanceKeys = {"enabled", "weight_mm", "gate", "min_bones",
                                                  "window"};
const std::vector<std::string> kServiceKeys = {
    "role", "frames", "log_level", "watchdog_s", "metrics_interval_s", "preview", "http"};
const std::vector<std::string> kFramesKeys = {"encoding", "jpeg_quality"};
const std::vector<std::string> kPreviewKeys = {"enabled", "rate_hz", "width", "quality"};
const std::vector<std::string> kServiceHttpKeys = {"listen"};

// "HOST:PORT" with an IPv4 literal and a port 0-65535 (what the HTTP server binds; the http module
// checks the same when it starts), or "".
bool valid_listen_address(const std::string& s) {
  if (s.empty()) return true;
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= s.size() || s.size() - colon > 6)
    return false;
  for (std::size_t i = colon + 1; i < s.size(); ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  if (std::stoi(s.substr(colon + 1)) > 65535) return false;
  in_addr addr{};
  return ::inet_pton(AF_INET, s.substr(0, colon).c_str(), &addr) == 1;
}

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
                                           InputKind kind) {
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
    if (!reader_.expect_map(node, "rig")) return;
    reader_.check_keys(node, kRigKeys, "rig");
    if (node["name"]) {
      if (auto s = reader_.string(node["name"], "rig.name")) {
        if (s->empty()) reader_.error(node["name"], "rig.name must not be empty");
        if (s->size() > kMaxRigNameBytes)
          reader_.error(node["name"], "rig.name is " + std::to_string(s->size()) +
                                          " bytes long, more than the " +
                                          std::to_string(kMaxRigNameBytes) +
                                          " that fit a DDS writer's user data");
        rig_.name = *s;
      }
    }
    if (node["units"]) {
      if (auto s = reader_.choice(node["units"], "rig.units", {"mm", "m"})) rig_.units = *s;
    }
    if (node["axes"]) {
      // MvP regresses joints in a z-up world: a y-down (Panoptic) calibration must be converted
      // on import (`mvpctl calib import --panoptic` does), not declared here.
      if (auto s = reader_.choice(node["axes"], "rig.axes", {"z-up"})) rig_.axes = *s;
    }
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
    auto file = existing_file(node["file"], label + " calibration.file", InputKind::kCalibration);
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
        if (auto f = open_input_file(*file, InputKind::kCalibration); f.ok()) {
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

  // `scene: people | actors | charuco` and, for charuco, `board: FILE` (read and checked here, so
  // that a bad board is reported at its place in the rig, not when the camera opens).
  void parse_synthetic_scene(const YAML::Node& node, const std::string& where,
                             capture::SyntheticOptions& y) {
    if (node["scene"])
      if (auto v = reader_.choice(node["scene"], where + ".scene", {"people", "actors", "charuco"}))
        y.scene = *v == "charuco"  ? capture::SyntheticSceneKind::kCharuco
                  : *v == "actors" ? capture::SyntheticSceneKind::kActors
                                   : capture::SyntheticSceneKind::kPeople;
    if (y.scene != capture::SyntheticSceneKind::kCharuco) {
      if (node["board"]) reader_.error(node["board"], where + ".board needs scene: charuco");
      if (node["floor_frames"])
        reader_.error(node["floor_frames"], where + ".floor_frames needs scene: charuco");
      return;
    }
    if (node["floor_frames"])
      if (auto v = reader_.integer(node["floor_frames"], where + ".floor_frames", 0, 1000000))
        y.floor_frames = static_cast<int>(*v);
    if (!node["board"]) {
      reader_.error(node, where +
                              " (scene charuco) needs 'board', a board file from "
                              "`mvpctl calib board`");
      return;
    }
    auto p = reader_.string(node["board"], where + ".board");
    if (!p) return;
    y.board = resolve_path(*p);
    auto board = calib::load_board(y.board);
    if (!board.ok()) reader_.error(node["board"], where + ".board: " + board.error().message);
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
    std::vector<std::string> allowed = kCommonSourceKeys;
    const auto& specific = kSourceKeys.at(*type);
    allowed.insert(allowed.end(), specific.begin(), specific.end());
    reader_.check_keys(node, allowed, where + " (type " + *type + ")");

    auto int_field = [&](const char* key, int& out, long long lo, long long hi) {
      if (node[key])
        if (auto v = reader_.integer(node[key], where + "." + key, lo, hi))
          out = static_cast<int>(*v);
    };
    auto text_field = [&](const char* key, std::string& out) {
      if (node[key])
        if (auto v = reader_.string(node[key], where + "." + key)) out = *v;
    };
    auto bool_field = [&](const char* key, bool& out) {
      if (node[key])
        if (auto v = reader_.boolean(node[key], where + "." + key)) out = *v;
    };
    auto auto_or_number = [&](const char* key, std::optional<double>& out, double lo, double hi) {
      if (!node[key]) return;
      if (node[key].IsScalar() && node[key].Scalar() == "auto") {
        out.reset();
      } else if (auto v = reader_.number(node[key], where + "." + key + " (a number or 'auto')", lo,
                                         hi)) {
        out = *v;
      }
    };
    int_field("width", s.width, 1, 16384);
    int_field("height", s.height, 1, 16384);
    if (node["fps"])
      if (auto v = reader_.number(node["fps"], where + ".fps", 0.1, 1000)) s.fps = *v;
    const auto& formats = kPixelFormats.at(*type);
    s.pixel_format = formats.front();
    if (node["pixel_format"])
      if (auto v = reader_.choice(node["pixel_format"], where + ".pixel_format", formats))
        s.pixel_format = *v;
    auto_or_number("exposure_us", s.exposure_us, 1, 1e7);
    auto_or_number("gain_db", s.gain_db, -20, 60);
    if (node["trigger"]) {
      if (auto v = reader_.choice(node["trigger"], where + ".trigger",
                                  {"free-run", "software", "hardware"})) {
        s.trigger = *v == "free-run"   ? TriggerMode::kFreeRun
                    : *v == "software" ? TriggerMode::kSoftware
                                       : TriggerMode::kHardware;
      }
    }
    text_field("trigger_line", s.trigger_line);
    int_field("buffers", s.buffers, 2, 64);

    if (auto* v = std::get_if<capture::V4l2Options>(&s.device)) {
      if (!node["device"]) reader_.error(node, where + " (v4l2) needs 'device', e.g. /dev/video0");
      text_field("device", v->device);
      if (s.trigger == TriggerMode::kSoftware)
        reader_.error(node["trigger"], where + ": V4L2 cameras cannot be software-triggered");
    } else if (auto* g = std::get_if<capture::GigeOptions>(&s.device)) {
      text_field("address", g->address);
      text_field("serial", g->serial);
      text_field("camera_name", g->camera_name);
      const int given = !g->address.empty() + !g->serial.empty() + !g->camera_name.empty();
      if (given != 1)
        reader_.error(node, where +
                                " (gige) needs exactly one of 'address', 'serial' or "
                                "'camera_name'");
      if (!g->address.empty()) {
        static const std::regex kIpv4(
            "((25[0-5]|2[0-4][0-9]|1?[0-9]?[0-9])\\.){3}(25[0-5]|2[0-4][0-9]|1?[0-9]?[0-9])");
        if (!std::regex_match(g->address, kIpv4))
          reader_.error(node["address"],
                        where + ".address '" + g->address + "' is not an IPv4 address");
      }
      int_field("packet_size", g->packet_size, 0, 16384);
      bool_field("packet_resend", g->packet_resend);
      int_field("offset_x", g->offset_x, 0, 16384);
      int_field("offset_y", g->offset_y, 0, 16384);
    } else if (auto* r = std::get_if<capture::ReplayOptions>(&s.device)) {
      if (!node["path"]) {
        reader_.error(node, where + " (replay) needs 'path', the recording directory");
      } else if (auto p = reader_.string(node["path"], where + ".path")) {
        r->path = resolve_path(*p);
        std::error_code ec;
        if (!fs::is_directory(r->path, ec))
          reader_.error(node["path"],
                        where + ".path: recording directory '" + r->path + "' does not exist");
      }
      text_field("camera", r->camera);
      if (r->camera.empty()) r->camera = cam.name;
      bool_field("loop", r->loop);
      bool_field("realtime", r->realtime);
    } else if (auto* y = std::get_if<capture::SyntheticOptions>(&s.device)) {
      int_field("persons", y->persons, 0, 100);
      if (node["seed"])
        if (auto v = reader_.integer(node["seed"], where + ".seed", 0, (1LL << 62)))
          y->seed = static_cast<std::uint64_t>(*v);
      parse_synthetic_scene(node, where, *y);
    } else if (auto* d = std::get_if<capture::DdsOptions>(&s.device)) {
      for (const char* key : {"rig", "camera"}) {
        std::string& out = std::string(key) == "rig" ? d->rig : d->camera;
        if (!node[key]) {
          reader_.error(node, where + " (dds) needs '" + key + "': the capture node's " +
                                  (std::string(key) == "rig" ? "rig name" : "camera name"));
        } else if (auto v = reader_.string(node[key], where + "." + key)) {
          if (v->empty())
            reader_.error(node[key], where + "." + key + " is empty");
          else if (v->size() > kMaxRigNameBytes)
            reader_.error(node[key], where + "." + key + " is " + std::to_string(v->size()) +
                                         " bytes long, more than the " +
                                         std::to_string(kMaxRigNameBytes) + " a name may have");
          else
            out = *v;
        }
      }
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

  void parse_sync(const YAML::Node& node) {
    if (!reader_.expect_map(node, "sync")) return;
    reader_.check_keys(node, kSyncKeys, "sync");
    SyncConfig& s = rig_.sync;
    if (node["tolerance_ms"])
      if (auto v = reader_.number(node["tolerance_ms"], "sync.tolerance_ms", 0, 10000))
        s.tolerance_ms = *v;
    if (node["max_wait_ms"])
      if (auto v = reader_.number(node["max_wait_ms"], "sync.max_wait_ms", 0, 60000))
        s.max_wait_ms = *v;
    if (node["match"])
      if (auto v = reader_.choice(node["match"], "sync.match", {"timestamp", "trigger"}))
        s.match = *v == "trigger" ? SyncMatch::kTrigger : SyncMatch::kTimestamp;
    if (node["use_device_timestamps"])
      if (auto v = reader_.boolean(node["use_device_timestamps"], "sync.use_device_timestamps"))
        s.use_device_timestamps = *v;
    if (node["incomplete"])
      if (auto v = reader_.choice(node["incomplete"], "sync.incomplete", {"drop", "partial"}))
        s.incomplete = *v == "partial" ? IncompletePolicy::kPartial : IncompletePolicy::kDrop;
    if (node["ring_size"])
      if (auto v = reader_.integer(node["ring_size"], "sync.ring_size", 1, 1024)) s.ring_size = *v;
    if (node["ring_policy"])
      if (auto v = reader_.choice(node["ring_policy"], "sync.ring_policy", {"latest", "lossless"}))
        s.ring_policy = *v == "latest" ? RingPolicy::kKeepNewest : RingPolicy::kBlockProducer;
  }

  void parse_inference(const YAML::Node& node, const YAML::Node& cameras_node) {
    if (!reader_.expect_map(node, "inference")) return;
    reader_.check_keys(node, kInferenceKeys, "inference");
    InferenceConfig& s = rig_.inference;
    s.enabled = true;
    if (!node["model_config"]) reader_.error(node, "inference needs 'model_config'");
    if (!node["checkpoint"]) reader_.error(node, "inference needs 'checkpoint'");
    if (node["model_config"]) {
      if (auto p = existing_file(node["model_config"], "inference.model_config",
                                 InputKind::kModelConfig)) {
        s.model_config = *p;
        if (options_.model_views) {
          // The caller reads the model file (inference owns its format); config only checks that
          // the rig fits it, at the place a user would fix.
          Result<int> views = options_.model_views(*p);
          if (!views.ok()) {
            reader_.error(node["model_config"], "inference.model_config: " + views.error().message);
          } else {
            s.model_views = *views;
            const int cameras = static_cast<int>(rig_.cameras.size());
            if (cameras > 0 && cameras != *views) {
              reader_.error(cameras_node, "the rig has " + std::to_string(cameras) +
                                              " cameras but the model in '" + *p + "' takes " +
                                              std::to_string(*views) + " views");
            }
          }
        }
      }
    }
    if (node["checkpoint"])
      if (auto p =
              existing_file(node["checkpoint"], "inference.checkpoint", InputKind::kCheckpoint))
        s.checkpoint = *p;
    if (node["device"]) {
      if (auto v = reader_.string(node["device"], "inference.device")) {
        static const std::regex kDevice("cpu|cuda(:[0-9]{1,2})?");
        if (!std::regex_match(*v, kDevice))
          reader_.error(node["device"],
                        "inference.device must be cpu, cuda or cuda:N, not '" + *v + "'");
        s.device = *v;
      }
    }
    if (node["precision"])
      if (auto v =
              reader_.choice(node["precision"], "inference.precision", {"fp32", "fp16", "bf16"})) {
        s.precision = *v;
        if (*v == "fp16" && s.device == "cpu")
          reader_.error(node["precision"], "inference.precision fp16 needs a cuda device");
      }
    if (node["score_threshold"])
      if (auto v = reader_.number(node["score_threshold"], "inference.score_threshold", 0, 1))
        s.score_threshold = *v;
    if (node["threads"])
      if (auto v = reader_.integer(node["threads"], "inference.threads", 0, 256)) s.threads = *v;
  }

  // Types are checked here (YamlReader); ranges only by the tracker's option_problems(), the one
  // statement of what the tracker accepts, each problem placed at the key it names.
  void parse_tracking(const YAML::Node& node) {
    if (!reader_.expect_map(node, "tracking")) return;
    reader_.check_keys(node, kTrackingKeys, "tracking");
    TrackingConfig& t = rig_.tracking;
    tracking::TrackerOptions& o = t.options;
    // Field key (as option_problems() names it) -> the node it was read from. Nodes are stored
    // by copy construction only: assigning a YAML::Node would overwrite the document.
    std::map<std::string, YAML::Node> at;
    // Wide bounds: only what the type can hold; the tracker's checks give the real ranges.
    constexpr double kHuge = 1e300;
    constexpr double kFloatMax = 3.0e38;
    auto flag = [&](const YAML::Node& map, const std::string& prefix, const char* key, bool& out) {
      if (!map[key]) return;
      at.emplace(prefix + key, map[key]);
      if (auto v = reader_.boolean(map[key], "tracking." + prefix + key)) out = *v;
    };
    auto real = [&](const YAML::Node& map, const std::string& prefix, const char* key,
                    double& out) {
      if (!map[key]) return;
      at.emplace(prefix + key, map[key]);
      if (auto v = reader_.number(map[key], "tracking." + prefix + key, -kHuge, kHuge)) out = *v;
    };
    auto real32 = [&](const YAML::Node& map, const char* key, float& out) {
      if (!map[key]) return;
      at.emplace(key, map[key]);
      if (auto v = reader_.number(map[key], std::string("tracking.") + key, -kFloatMax, kFloatMax))
        out = static_cast<float>(*v);
    };
    auto whole = [&](const YAML::Node& map, const char* key, int& out) {
      if (!map[key]) return;
      at.emplace(key, map[key]);
      if (auto v = reader_.integer(map[key], std::string("tracking.") + key, INT_MIN, INT_MAX))
        out = static_cast<int>(*v);
    };
    flag(node, "", "enabled", t.enabled);
    whole(node, "num_joints", o.num_joints);
    real32(node, "joint_confidence_threshold", o.joint_confidence_threshold);
    real(node, "", "nms_distance_mm", o.nms_distance_mm);
    flag(node, "", "nms_fuse", o.nms_fuse);
    real(node, "", "gate_mm", o.gate_mm);
    real(node, "", "gate_growth_mm_per_s", o.gate_growth_mm_per_s);
    real(node, "", "rescue_s", o.rescue_s);
    real32(node, "new_track_min_score", o.new_track_min_score);
    whole(node, "confirm_hits", o.confirm_hits);
    whole(node, "confirm_window", o.confirm_window);
    real(node, "", "coast_s", o.coast_s);
    real(node, "", "delete_s", o.delete_s);
    real(node, "", "coast_age_ratio", o.coast_age_ratio);
    real(node, "", "extrapolate_s", o.extrapolate_s);
    flag(node, "", "include_tentative", o.include_tentative);
    if (node["filter"]) {
      at.emplace("filter", node["filter"]);
      if (auto v = reader_.choice(node["filter"], "tracking.filter", {"kalman", "one_euro"}))
        o.filter = *v == "kalman" ? tracking::FilterType::kKalman : tracking::FilterType::kOneEuro;
    }
    if (node["one_euro"] && reader_.expect_map(node["one_euro"], "tracking.one_euro")) {
      const YAML::Node e = node["one_euro"];
      reader_.check_keys(e, kOneEuroKeys, "tracking.one_euro");
      real(e, "one_euro.", "min_cutoff_hz", o.one_euro.min_cutoff_hz);
      real(e, "one_euro.", "beta_per_mm", o.one_euro.beta_per_mm);
      real(e, "one_euro.", "d_cutoff_hz", o.one_euro.d_cutoff_hz);
    }
    if (node["kalman"] && reader_.expect_map(node["kalman"], "tracking.kalman")) {
      const YAML::Node k = node["kalman"];
      reader_.check_keys(k, kKalmanKeys, "tracking.kalman");
      real(k, "kalman.", "process_noise_mm_s2", o.kalman.process_noise_mm_s2);
      real(k, "kalman.", "measurement_noise_mm", o.kalman.measurement_noise_mm);
      real(k, "kalman.", "initial_velocity_std_mm_s", o.kalman.initial_velocity_std_mm_s);
      real(k, "kalman.", "output_process_noise_mm_s2", o.kalman.output_process_noise_mm_s2);
    }
    if (node["bones"]) {
      parse_bones(node["bones"], o, at);
    } else if (o.num_joints != tracking::TrackerOptions{}.num_joints) {
      // The default bones are the 15-joint skeleton's; another skeleton has no default.
      o.bones.clear();
    }
    real(node, "", "bone_tolerance", o.bone_tolerance);
    real(node, "", "bone_outlier_weight", o.bone_outlier_weight);
    whole(node, "bone_warmup_hits", o.bone_warmup_hits);
    real(node, "", "agreement_mm", o.agreement_mm);
    real(node, "", "confidence_time_constant_s", o.confidence_time_constant_s);
    if (node["appearance"] && reader_.expect_map(node["appearance"], "tracking.appearance")) {
      const YAML::Node a = node["appearance"];
      reader_.check_keys(a, kAppearanceKeys, "tracking.appearance");
      flag(a, "appearance.", "enabled", o.appearance.enabled);
      real(a, "appearance.", "weight_mm", o.appearance.weight_mm);
      real(a, "appearance.", "gate", o.appearance.gate);
      if (a["min_bones"]) {
        at.emplace("appearance.min_bones", a["min_bones"]);
        if (auto v =
                reader_.integer(a["min_bones"], "tracking.appearance.min_bones", INT_MIN, INT_MAX))
          o.appearance.min_bones = static_cast<int>(*v);
      }
      real(a, "appearance.", "window", o.appearance.window);
    }

    for (const auto& p : tracking::option_problems(o)) {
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

  // `bones: skeleton` (the published 15-joint skeleton) or a list of [a, b] joint pairs.
  void parse_bones(const YAML::Node& b, tracking::TrackerOptions& o,
                   std::map<std::string, YAML::Node>& at) {
    at.emplace("bones", b);
    if (b.IsScalar()) {
      if (reader_.choice(b, "tracking.bones (or a list of [a, b] joint pairs)", {"skeleton"}))
        o.bones = tracking::panoptic15_bones();
      return;
    }
    if (!reader_.expect_sequence(b, "tracking.bones (skeleton or a list of [a, b] joint pairs)"))
      return;
    o.bones.clear();
    for (std::size_t i = 0; i < b.size(); ++i) {
      const YAML::Node pair = b[i];
      const std::string what = "tracking.bones[" + std::to_string(i) + "]";
      if (!pair.IsSequence() || pair.size() != 2) {
        reader_.error(pair, what + " must be a pair [a, b] of joint indices");
        continue;
      }
      auto first = reader_.integer(pair[0], what + "[0]", INT_MIN, INT_MAX);
      auto second = reader_.integer(pair[1], what + "[1]", INT_MIN, INT_MAX);
      if (!first || !second) continue;
      // Keyed by its index in o.bones, which option_problems() names.
      at.emplace("bones[" + std::to_string(o.bones.size()) + "]", pair);
      o.bones.emplace_back(static_cast<int>(*first), static_cast<int>(*second));
    }
  }

  void parse_transport(const YAML::Node& node) {
    if (!reader_.expect_map(node, "transport")) return;
    reader_.check_keys(node, kTransportKeys, "transport");
    TransportConfig& s = rig_.transport;
    // DDS maps domain ids to UDP ports; ids above 232 overflow the port range.
    if (node["domain"])
      if (auto v = reader_.integer(node["domain"], "transport.domain", 0, 232)) s.domain = *v;
    if (node["topics"] && reader_.expect_map(node["topics"], "transport.topics")) {
      const YAML::Node t = node["topics"];
      reader_.check_keys(t, kTopicKeys, "transport.topics");
      static const std::regex kTopic("[A-Za-z_][A-Za-z0-9_/]{0,200}");
      auto topic = [&](const char* key, std::string& out) {
        if (!t[key]) return;
        auto v = reader_.string(t[key], std::string("transport.topics.") + key);
        if (!v) return;
        if (!std::regex_match(*v, kTopic)) {
          reader_.error(t[key], std::string("transport.topics.") + key + " '" + *v +
                                    "' must start with a letter or '_' and hold only letters, "
                                    "digits, '_' and '/'");
          return;
        }
        out = *v;
      };
      topic("poses", s.pose_topic);
      topic("skeleton", s.skeleton_topic);
      topic("status", s.status_topic);
      topic("preview", s.preview_topic);
      topic("frames", s.frames_topic);
    }
    if (node["ros2_compatible"])
      if (auto v = reader_.boolean(node["ros2_compatible"], "transport.ros2_compatible"))
        s.ros2_compatible = *v;
    if (node["qos"] && reader_.expect_map(node["qos"], "transport.qos")) {
      const YAML::Node q = node["qos"];
      reader_.check_keys(q, kQosKeys, "transport.qos");
      if (q["reliability"])
        if (auto v = reader_.choice(q["reliability"], "transport.qos.reliability",
                                    {"best-effort", "reliable"}))
          s.qos.reliability = *v == "reliable" ? Reliability::kReliable : Reliability::kBestEffort;
      if (q["history_depth"])
        if (auto v = reader_.integer(q["history_depth"], "transport.qos.history_depth", 1, 10000))
          s.qos.history_depth = *v;
      if (q["deadline_ms"])
        if (auto v = reader_.number(q["deadline_ms"], "transport.qos.deadline_ms", 0, 3.6e6))
          s.qos.deadline_ms = *v;
      if (q["liveliness_ms"])
        if (auto v = reader_.number(q["liveliness_ms"], "transport.qos.liveliness_ms", 0, 3.6e6))
          s.qos.liveliness_ms = *v;
    }
    if (node["cyclonedds_xml"]) {
      if (auto v = reader_.string(node["cyclonedds_xml"], "transport.cyclonedds_xml")) {
        const bool inline_xml = v->find('<') != std::string::npos;
        if (inline_xml) {
          s.cyclonedds_xml = *v;
        } else {
          std::string p = v->rfind("file://", 0) == 0 ? v->substr(7) : *v;
          p = resolve_path(p);
          // Cyclone DDS reads the file itself: check here that it is a regular file of sane
          // size, so a FIFO or device never reaches it.
          Status usable = check_input_file(p, InputKind::kDdsConfig);
          if (!usable.ok() && usable.error().code == ErrorCode::kNotFound) {
            reader_.error(node["cyclonedds_xml"], "transport.cyclonedds_xml: file '" + p +
                                                      "' does not exist (inline XML must start "
                                                      "with '<')");
          } else if (!usable.ok()) {
            reader_.error(node["cyclonedds_xml"],
                          "transport.cyclonedds_xml: " + usable.error().message);
          }
          s.cyclonedds_xml = "file://" + p;
        }
      }
    }
    if (node["publish_timeout_ms"])
      if (auto v =
              reader_.number(node["publish_timeout_ms"], "transport.publish_timeout_ms", 0, 1000))
        s.publish_timeout_ms = *v;
    if (node["allow_redundant_publishers"])
      if (auto v = reader_.boolean(node["allow_redundant_publishers"],
                                   "transport.allow_redundant_publishers"))
        s.allow_redundant_publishers = *v;
  }

  void parse_service(const YAML::Node& node) {
    if (!reader_.expect_map(node, "service")) return;
    reader_.check_keys(node, kServiceKeys, "service");
    ServiceConfig& s = rig_.service;
    if (node["role"])
      if (auto v = reader_.choice(node["role"], "service.role", {"all", "capture", "inference"}))
        s.role = *v == "capture"     ? ServiceRole::kCapture
                 : *v == "inference" ? ServiceRole::kInference
                                     : ServiceRole::kAll;
    if (const YAML::Node f = node["frames"]) {
      if (reader_.expect_map(f, "service.frames")) {
        reader_.check_keys(f, kFramesKeys, "service.frames");
        if (f["encoding"])
          if (auto v = reader_.choice(f["encoding"], "service.frames.encoding", {"jpeg", "raw"}))
            s.frames.encoding = *v == "raw" ? FrameEncoding::kRaw : FrameEncoding::kJpeg;
        if (f["jpeg_quality"])
          if (auto v = reader_.integer(f["jpeg_quality"], "service.frames.jpeg_quality", 1, 100))
            s.frames.jpeg_quality = static_cast<int>(*v);
      }
    }
    if (node["log_level"])
      if (auto v = reader_.choice(node["log_level"], "service.log_level",
                                  {"trace", "debug", "info", "warn", "error", "critical", "off"}))
        s.log_level = *v;
    if (node["watchdog_s"])
      if (auto v = reader_.number(node["watchdog_s"], "service.watchdog_s", 0.1, 3600))
        s.watchdog_s = *v;
    if (node["metrics_interval_s"])
      if (auto v =
              reader_.number(node["metrics_interval_s"], "service.metrics_interval_s", 0.1, 3600))
        s.metrics_interval_s = *v;
    if (const YAML::Node http = node["http"]) {
      if (reader_.expect_map(http, "service.http")) {
        reader_.check_keys(http, kServiceHttpKeys, "service.http");
        if (http["listen"]) {
          if (auto v = reader_.string(http["listen"], "service.http.listen")) {
            if (valid_listen_address(*v)) {
              s.http_listen = *v;
            } else {
              reader_.error(http["listen"],
                            "service.http.listen: '" + *v +
                                "' is not HOST:PORT with an IPv4 address and a port 0-65535 "
                                "(e.g. 127.0.0.1:9464), or '' to turn the endpoints off");
            }
          }
        }
      }
    }
    if (node["preview"]) parse_preview(node["preview"]);
  }

  void parse_preview(const YAML::Node& node) {
    if (!reader_.expect_map(node, "service.preview")) return;
    reader_.check_keys(node, kPreviewKeys, "service.preview");
    PreviewConfig& p = rig_.service.preview;
    if (node["enabled"])
      if (auto v = reader_.boolean(node["enabled"], "service.preview.enabled")) p.enabled = *v;
    if (node["rate_hz"])
      if (auto v = reader_.number(node["rate_hz"], "service.preview.rate_hz", 0.1, 30))
        p.rate_hz = *v;
    if (node["width"])
      if (auto v = reader_.integer(node["width"], "service.preview.width", 16, 4096))
        p.width = static_cast<int>(*v);
    if (node["quality"])
      if (auto v = reader_.integer(node["quality"], "service.preview.quality", 1, 100))
        p.quality = static_cast<int>(*v);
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
