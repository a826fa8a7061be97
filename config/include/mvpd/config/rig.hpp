// The resolved rig configuration: what one rig YAML file (docs/configuration.md) describes, with
// every default filled in and every path made absolute. Produced only by load_rig_config(), which
// validates the whole file first, so a RigConfig that exists is consistent: camera names are
// unique, every camera has a calibration, referenced files exist.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mvpd/calibration/camera.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd/inference/options/options.hpp"
#include "mvpd/tracking/options/options.hpp"
#include "mvpd/transport/options/options.hpp"

namespace mvpd::config {

// The cameras, source, sync and ring options are capture's types
// (mvpd/capture/options/options.hpp): config parses into them. The names below spell them in the
// schema's terms for its callers.
using SourceType = capture::SourceType;
using TriggerMode = capture::TriggerMode;
using SourceConfig = capture::SourceOptions;

using CameraConfig = capture::CameraOptions;

using IncompletePolicy = capture::IncompletePolicy;
using SyncMatch = capture::SyncMatch;
using RingPolicy = capture::RingPolicy;
using SyncConfig = capture::SyncOptions;

// The `inference:` section: inference's own RunOptions (mvpd/inference/options/options.hpp).
using InferenceConfig = inference::RunOptions;

// The `tracking:` section (docs/configuration.md, docs/tracking.md). The options are the
// tracker's own type (mvpd/tracking/options/options.hpp), validated by its option_problems().
struct TrackingConfig {
  // false: the daemon publishes the network's persons as they come (id 0, no smoothing).
  bool enabled = true;
  // The tracker's defaults, except `bones`: the published skeleton's (panoptic15_bones()) when
  // the file does not name any, so the bone-length check is on by default.
  tracking::TrackerOptions options = default_tracker_options();

  static tracking::TrackerOptions default_tracker_options() {
    tracking::TrackerOptions o;
    o.bones = tracking::panoptic15_bones();
    return o;
  }
};

// The `transport:` section: transport's own Options (mvpd/transport/options/options.hpp), which
// the daemon and mvpctl hand to transport as they are, and what the rig adds.
using Reliability = transport::Reliability;
using QosConfig = transport::Qos;

struct TransportConfig : transport::Options {
  // false (default): a second mvpd publishing this rig on the same topic and domain is refused
  // (the one started later exits 1); true: redundant publishers are intended (hot standby).
  bool allow_redundant_publishers = false;
};

// `service.preview`: low-rate downscaled JPEG images of every camera on the preview topic, for
// the viewer's camera tiles (docs/viewer.md). Off by default: encoding costs CPU.
struct PreviewConfig {
  bool enabled = false;
  double rate_hz = 2;  // images per second per camera (0.1..30)
  int width = 320;     // JPEG width in pixels (16..4096; the height keeps the aspect ratio)
  int quality = 70;    // JPEG quality (1..100)
};

// `service.role`: what this mvpd does with its rig (docs/configuration.md#service).
enum class ServiceRole {
  kAll,        // `all` (default): capture, inference and publishing in one process
  kCapture,    // `capture`: grab the local cameras and publish their frames; no model
  kInference,  // `inference`: run the model on cameras that may be remote (`source: dds`)
};
const char* to_string(ServiceRole role);

enum class FrameEncoding { kJpeg, kRaw };

// `service.frames`: how a capture node puts its frames on the frames topic.
struct FramesConfig {
  FrameEncoding encoding = FrameEncoding::kJpeg;  // raw: the pixels as delivered, lossless
  int jpeg_quality = 90;                          // 1..100
};

struct ServiceConfig {
  ServiceRole role = ServiceRole::kAll;
  FramesConfig frames;
  std::string log_level = "info";
  double watchdog_s = 10;         // stall time after which the watchdog pings stop
  double metrics_interval_s = 5;  // health log / status topic period
  PreviewConfig preview;
  // service.http.listen: where GET /healthz and /metrics are served, "HOST:PORT" with an IPv4
  // address (port 0: any free port, logged); "" turns the endpoints off. Loopback by default:
  // any other address is the operator's explicit choice (docs/service.md).
  std::string http_listen = "127.0.0.1:9464";
};

// Limits of a rig file, each refused by the loader (so `mvpctl config check` refuses what mvpd
// would); docs/reliability.md#limits says where each comes from.
//
// rig.name (and a dds source's rig) travels in the DDS writers' USER_DATA, whose bytes are at
// most 65528 (a 16-bit RTPS parameter length); the writer identity around the name takes at
// most 256 of them (transport/writer_identity.hpp; a test checks the sum).
inline constexpr std::size_t kMaxRigNameBytes = 65528 - 256;
// Cameras per rig: twice the largest multi-camera capture rig in use, the CMU Panoptic Studio's
// 521 sensors (480 VGA, 31 HD cameras, 10 Kinects). A model bounds its own rig further (its
// view count).
inline constexpr std::size_t kMaxCameras = 1024;

// The cameras and sync (`cameras`, `sync`) are capture's RigOptions, a base so that capture takes
// a RigConfig as what it is to capture and nothing more.
struct RigConfig : capture::RigOptions {
  std::string source_file;  // absolute path of the YAML it came from
  std::string name;
  std::string units = "mm";  // length unit used in the file (mm or m); RigConfig holds mm
  std::string axes = "z-up";
  InferenceConfig inference;
  TrackingConfig tracking;  // absent section: enabled, defaults
  TransportConfig transport;
  ServiceConfig service;
};

const char* to_string(SourceType type);
const char* to_string(TriggerMode mode);
const char* to_string(RingPolicy policy);
const char* to_string(Reliability reliability);

}  // namespace mvpd::config
