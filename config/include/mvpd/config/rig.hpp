// The resolved rig configuration: what one rig YAML file (docs/configuration.md) describes, with
// every default filled in and every path made absolute. Produced only by load_rig_config(), which
// validates the whole file first, so a RigConfig that exists is consistent: camera names are
// unique, every camera has a calibration, referenced files exist.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mvpd/calibration/camera.hpp"

namespace mvpd::config {

enum class SourceType { kV4l2, kGige, kReplay, kSynthetic };
enum class TriggerMode { kFreeRun, kSoftware, kHardware };

struct SourceConfig {
  SourceType type = SourceType::kSynthetic;
  // v4l2
  std::string device;  // e.g. /dev/video0
  // gige: exactly one of address / serial / camera_name is set
  std::string address;  // IPv4 address, opened without discovery
  std::string serial;
  std::string camera_name;  // Aravis device id ("Vendor-Model-Serial")
  int packet_size = 0;      // bytes; 0 = negotiate
  int packet_resend = 1;    // bool: ask for resends of lost packets
  // replay
  std::string path;           // recording directory
  std::string replay_camera;  // camera name inside the recording (default: this camera's name)
  bool loop = false;
  bool realtime = true;  // pace by the recorded timestamps; false = as fast as consumed
  // synthetic
  int persons = 3;
  std::uint64_t seed = 1;
  // common
  int width = 0;  // 0 = the calibration's image size
  int height = 0;
  double fps = 30.0;
  std::string
      pixel_format;  // yuyv, mjpeg, grey, rgb24, nv12, mono8, bayer_rg8, bayer_gr8, bayer_bg8, rgb8
  std::optional<double> exposure_us;  // nullopt = auto
  std::optional<double> gain_db;      // nullopt = auto
  TriggerMode trigger = TriggerMode::kFreeRun;
  std::string trigger_line = "Line0";  // hardware trigger input
  int buffers = 4;                     // driver / stream buffer pool depth
  // ROI offset (gige)
  int offset_x = 0;
  int offset_y = 0;
};

struct CameraConfig {
  std::string name;
  SourceConfig source;
  calib::Camera calibration;  // name, size and parameters, in mm
};

enum class IncompletePolicy { kDrop };  // MvP needs every view: incomplete sets are dropped
enum class SyncMatch { kTimestamp, kTrigger };
enum class RingPolicy { kLatest, kLossless };

struct SyncConfig {
  double tolerance_ms = 5.0;
  SyncMatch match = SyncMatch::kTimestamp;
  bool use_device_timestamps = false;  // false: host receive time (CLOCK_MONOTONIC)
  IncompletePolicy incomplete = IncompletePolicy::kDrop;
  int ring_size = 4;  // frame sets between capture and inference
  RingPolicy ring_policy = RingPolicy::kLatest;
  double max_wait_ms = 100.0;  // how long a partial set may wait for its last view
};

struct InferenceConfig {
  bool enabled = false;            // false when the section is absent
  std::string model_config;        // official MvP config YAML (absolute path)
  std::string checkpoint;          // official state-dict file (absolute path)
  std::string device = "cpu";      // cpu | cuda | cuda:N
  std::string precision = "fp32";  // fp32 | fp16 (fp16 on CUDA only)
  double score_threshold = 0.1;
  int threads = 0;      // CPU intra-op threads; 0 = number of cores
  int model_views = 0;  // views the model was built for (read from model_config)
};

enum class Reliability { kBestEffort, kReliable };

struct QosConfig {
  Reliability reliability = Reliability::kBestEffort;
  int history_depth = 1;
  double deadline_ms = 0;    // 0 = infinite
  double liveliness_ms = 0;  // 0 = automatic, infinite lease
};

struct TransportConfig {
  int domain = 0;
  std::string pose_topic = "mvpd/poses";
  std::string skeleton_topic = "mvpd/skeleton";
  std::string status_topic = "mvpd/status";
  bool ros2_compatible = false;  // "rt/" prefix and ROS 2 type names
  QosConfig qos;
  std::string cyclonedds_xml;     // inline XML or a file path ("file://..." or an existing path)
  double publish_timeout_ms = 5;  // bound on how long a publish may block the inference worker
};

struct ServiceConfig {
  std::string log_level = "info";
  double watchdog_s = 10;         // stall time after which the watchdog pings stop
  double metrics_interval_s = 5;  // health log / status topic period
};

struct RigConfig {
  std::string source_file;  // absolute path of the YAML it came from
  std::string name;
  std::string units = "mm";  // length unit used in the file (mm or m); RigConfig holds mm
  std::string axes = "z-up";
  std::vector<CameraConfig> cameras;
  SyncConfig sync;
  InferenceConfig inference;
  TransportConfig transport;
  ServiceConfig service;
};

const char* to_string(SourceType type);
const char* to_string(TriggerMode mode);
const char* to_string(RingPolicy policy);
const char* to_string(Reliability reliability);

}  // namespace mvpd::config
