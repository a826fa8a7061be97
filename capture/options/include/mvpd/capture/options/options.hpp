// What a rig asks of capture: its cameras (name, calibration and the options of each source, one
// struct per source type held in a variant), the frame-set synchronization and the ring policy.
// Capture owns these types and takes nothing else of a rig; config/ parses the rig YAML
// (docs/configuration.md) into them (config::RigConfig is a RigOptions with the other sections).
// Header-only, on the standard library and calibration's camera type, so that the bottom layer
// (config) can include it without linking capture. Plain data: no functions that block or fail;
// thread safety as for any value type.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "mvpd/calibration/camera.hpp"

namespace mvpd::capture {

// The order matches SourceOptions::device's alternatives: SourceOptions::type() relies on it.
enum class SourceType { kV4l2, kGige, kReplay, kSynthetic, kDds };
enum class TriggerMode { kFreeRun, kSoftware, kHardware };

// `source: v4l2`
struct V4l2Options {
  std::string device;  // e.g. /dev/video0
};

// `source: gige`: exactly one of address / serial / camera_name is set (config checks it).
struct GigeOptions {
  std::string address;  // IPv4 address, opened without discovery
  std::string serial;
  std::string camera_name;    // Aravis device id ("Vendor-Model-Serial")
  int packet_size = 0;        // bytes; 0 = negotiate
  bool packet_resend = true;  // ask for resends of lost packets
  int offset_x = 0;           // ROI offset
  int offset_y = 0;
};

// `source: replay`
struct ReplayOptions {
  std::string path;    // recording directory (absolute once resolved by config)
  std::string camera;  // camera name inside the recording (config fills in the rig camera's name)
  bool loop = false;
  bool realtime = true;  // pace by the recorded timestamps; false = as fast as consumed
};

// What a synthetic camera renders (`scene:`).
enum class SyntheticSceneKind {
  kPeople,   // `people` (default): walking people with ground truth (capture/synthetic.hpp)
  kActors,   // `actors`: people with coloured body parts who also act (capture/synthetic.hpp)
  kCharuco,  // `charuco`: a ChArUco board waved through the volume (capture/synthetic_charuco.hpp)
};

// `source: synthetic`
struct SyntheticOptions {
  int persons = 3;
  std::uint64_t seed = 1;
  SyntheticSceneKind scene = SyntheticSceneKind::kPeople;
  std::string board;  // scene charuco: the board file (absolute once resolved by config)
  // Scene charuco: frames 0..floor_frames-1 show the board lying flat on the floor, printed face
  // up, its centre at the world origin and its columns along x (a board laid out to define the
  // rig's world: `mvpctl calib solve --origin board-on-floor`); 0 = never.
  int floor_frames = 0;
};

// `source: dds`: a camera of another mvpd (a capture node, `service.role: capture`) whose frames
// arrive on the DDS frames topic (transport.topics.frames), keyed by (rig, camera). Capture does
// not build these itself: the program that links transport injects a factory
// (PipelineOptions::external_sources); docs/configuration.md.
struct DdsOptions {
  std::string rig;     // the capture node's rig name (its rig.name)
  std::string camera;  // the camera's name in the capture node's rig
};

// One camera's source: the type-specific part plus the fields every source type accepts.
struct SourceOptions {
  std::variant<V4l2Options, GigeOptions, ReplayOptions, SyntheticOptions, DdsOptions> device =
      SyntheticOptions{};
  int width = 0;  // 0 = the calibration's image size
  int height = 0;
  double fps = 30.0;
  // yuyv, mjpeg, grey, rgb24, nv12 (v4l2); mono8, bayer_rg8, bayer_gr8, bayer_bg8, rgb8 (gige);
  // rgb24 (replay, synthetic). Empty = the source type's default.
  std::string pixel_format;
  std::optional<double> exposure_us;  // nullopt = auto
  std::optional<double> gain_db;      // nullopt = auto
  TriggerMode trigger = TriggerMode::kFreeRun;
  std::string trigger_line = "Line0";  // hardware trigger input
  int buffers = 4;                     // driver / stream buffer pool depth

  SourceType type() const { return static_cast<SourceType>(device.index()); }
  // The type-specific part, or nullptr when the source is of another type.
  const V4l2Options* v4l2() const { return std::get_if<V4l2Options>(&device); }
  const GigeOptions* gige() const { return std::get_if<GigeOptions>(&device); }
  const ReplayOptions* replay() const { return std::get_if<ReplayOptions>(&device); }
  const SyntheticOptions* synthetic() const { return std::get_if<SyntheticOptions>(&device); }
  const DdsOptions* dds() const { return std::get_if<DdsOptions>(&device); }
};

// What the synchronizer does when a view is missing:
//   kDrop     a set that lacks a view is dropped (counted): every set has every view.
//   kPartial  a camera that has delivered nothing for max_wait_ms (beyond two frame intervals)
//             is lost, and sets are made of
//             the views that came (its frame absent, Frame::empty()), as is a set whose last view
//             waited longer than max_wait_ms; the network runs on the views it has.
enum class IncompletePolicy { kDrop, kPartial };
enum class SyncMatch { kTimestamp, kTrigger };

// What the FrameSetRing between capture and its consumer does when the consumer is slower than
// the cameras (rig YAML `sync.ring_policy`).
enum class RingPolicy {
  // YAML `latest` (live use): a one-slot mailbox. A push never blocks; a set still waiting when
  // the next one arrives is overwritten (counted). The consumer always gets the newest set, and
  // sync.ring_size does not apply (more slots would only pin frame buffers).
  kKeepNewest,
  // YAML `lossless` (recording, replay): a FIFO of sync.ring_size slots; a push blocks while it
  // is full (back-pressure on the camera threads); nothing is dropped.
  kBlockProducer,
};

// Rig YAML `sync`: how frames of the cameras are matched into sets and handed on.
struct SyncOptions {
  double tolerance_ms = 5.0;
  SyncMatch match = SyncMatch::kTimestamp;
  bool use_device_timestamps = false;  // false: host receive time (CLOCK_MONOTONIC)
  IncompletePolicy incomplete = IncompletePolicy::kDrop;
  int ring_size = 4;  // frame sets between capture and inference; kBlockProducer only
  RingPolicy ring_policy = RingPolicy::kKeepNewest;
  double max_wait_ms = 100.0;  // how long a partial set may wait for its last view
};

// One camera of a rig (`cameras:` entry).
struct CameraOptions {
  std::string name;
  SourceOptions source;
  calib::Camera calibration;  // name, size and parameters, in mm
};

// What capture takes of a rig: its cameras, in the rig's order, and how their frames are matched.
struct RigOptions {
  std::vector<CameraOptions> cameras;
  SyncOptions sync;
};

}  // namespace mvpd::capture
