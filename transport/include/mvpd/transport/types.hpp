// Plain C++ types of the mvpd pose stream. They mirror transport/idl/mvpd_msgs.idl field by
// field; transport/ converts between these and the generated C types, so no user of the library
// sees a DDS header. Lengths are metres in the calibration's world frame; times are nanoseconds of
// CLOCK_MONOTONIC on the publishing host.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mvpd/base/clock.hpp"  // monotonic_ns(): the clock of stamp_ns and publish_ns

namespace mvpd::transport {

// Same layout as the wire type (four floats), so a person's joints go to DDS without a copy.
struct Joint {
  float x = 0;
  float y = 0;
  float z = 0;
  float confidence = 0;  // 0..1

  bool operator==(const Joint& o) const {
    return x == o.x && y == o.y && z == o.z && confidence == o.confidence;
  }
};

// A person's track state (Person_.state on the wire, Person_Constants::STATE_* in the IDL and
// Person.msg). A received frame with any other value is refused (PoseReader::rejected_frames()).
enum class TrackState : std::uint8_t {
  kUntracked = 0,  // no tracker ran (tracking disabled): id is 0, age_s 0
  kTentative = 1,  // a new track not yet confirmed (published only when the rig asks for it)
  kConfirmed = 2,  // matched to a detection of this frame set
  kCoasting = 3,   // not seen in this frame set: the pose is the track's prediction
};
inline constexpr std::uint8_t kMaxTrackState = 3;

// "untracked", "tentative", "confirmed", "coasting" (`mvpctl echo`); "invalid" for other values.
const char* to_string(TrackState state);

struct Person {
  float score = 0;       // 0..1
  std::uint32_t id = 0;  // track id >= 1, never reused within a run; 0 = untracked
  TrackState state = TrackState::kUntracked;
  float age_s = 0;  // seconds since the track began (finite, >= 0; 0 when untracked)
  std::vector<Joint> joints;

  bool operator==(const Person& o) const {
    return score == o.score && id == o.id && state == o.state && age_s == o.age_s &&
           joints == o.joints;
  }
};

struct PoseFrame {
  std::string rig;
  std::uint64_t seq = 0;          // frame-set sequence number
  std::int64_t stamp_ns = 0;      // capture time (mean camera time of the frame set)
  std::int64_t publish_ns = 0;    // set by PosePublisher::publish() when left 0
  std::uint32_t skeleton_id = 0;  // the Skeleton whose joint indices `joints` follow
  std::vector<Person> persons;

  // Everything but publish_ns, which the publisher fills in.
  bool same_content(const PoseFrame& o) const {
    return rig == o.rig && seq == o.seq && stamp_ns == o.stamp_ns && skeleton_id == o.skeleton_id &&
           persons == o.persons;
  }
};

struct Bone {
  std::uint16_t joint_a = 0;
  std::uint16_t joint_b = 0;
  bool operator==(const Bone& o) const { return joint_a == o.joint_a && joint_b == o.joint_b; }
};

struct Skeleton {
  std::string rig;
  std::uint32_t skeleton_id = 0;
  std::string name;
  std::vector<std::string> joint_names;
  std::vector<Bone> bones;

  bool operator==(const Skeleton& o) const {
    return rig == o.rig && skeleton_id == o.skeleton_id && name == o.name &&
           joint_names == o.joint_names && bones == o.bones;
  }
};

struct CameraStatus {
  std::string name;
  float fps = 0;
  std::uint64_t frames = 0;
  std::uint64_t drops = 0;
  std::string state;            // "streaming", "opened", "closed", "lost"
  float clock_offset_ms = 0;    // remote cameras (source: dds): estimated offset of the capture
                                // node's clock (this host's minus its, incl. the minimum delay)
  std::string source_host;      // remote cameras: the capture node's host; "" = a local camera
  std::int64_t source_pid = 0;  // remote cameras: the capture node's process id
};

struct PipelineStatus {
  std::string rig;
  std::int64_t stamp_ns = 0;
  std::string state;  // "starting", "running", "degraded", "stopping"
  std::vector<CameraStatus> cameras;
  std::uint64_t sync_drops = 0;
  float inference_fps = 0;
  float inference_p50_ms = 0;
  float inference_p99_ms = 0;
  std::uint64_t frames_published = 0;
  std::uint64_t publish_drops = 0;
};

// One camera's preview image (CameraPreview_ on the wire): a downscaled JPEG the daemon publishes
// a few times a second when the rig's service.preview is enabled.
inline constexpr std::size_t kMaxPreviewBytes = 4u << 20;  // readers refuse larger images

struct CameraPreview {
  std::string rig;
  std::string camera;         // the rig's camera name (the DDS key)
  std::uint64_t seq = 0;      // frame set the image came from
  std::int64_t stamp_ns = 0;  // capture time of the image
  std::uint32_t width = 0;    // of the JPEG
  std::uint32_t height = 0;
  std::uint32_t source_width = 0;  // of the camera image (the calibration's size)
  std::uint32_t source_height = 0;
  std::vector<std::uint8_t> jpeg;

  bool operator==(const CameraPreview& o) const {
    return rig == o.rig && camera == o.camera && seq == o.seq && stamp_ns == o.stamp_ns &&
           width == o.width && height == o.height && source_width == o.source_width &&
           source_height == o.source_height && jpeg == o.jpeg;
  }
};

// One camera frame on the frames topic (CameraFrame_ on the wire): what a capture node
// (service.role: capture) sends and an inference node's `source: dds` cameras receive.
inline constexpr std::size_t kMaxFrameBytes = 64u << 20;  // readers refuse larger samples

enum class FramePixelFormat : std::uint8_t { kGray8 = 1, kBgr8 = 2 };
enum class FrameEncoding : std::uint8_t { kRaw = 0, kJpeg = 1 };

struct CameraFrame {
  std::string rig;     // the capture node's rig (key)
  std::string camera;  // key
  std::uint64_t seq = 0;
  std::int64_t trigger_index = -1;
  std::int64_t device_ts_ns = 0;
  std::int64_t host_ts_ns = 0;  // CLOCK_MONOTONIC of the capture host
  // Received frames: the capture host's CLOCK_MONOTONIC when FramePublisher wrote it (the clock
  // offset estimate pairs it with the receive time). Ignored by publish(), which stamps it.
  std::int64_t publish_ns = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t stride = 0;
  FramePixelFormat format = FramePixelFormat::kBgr8;
  FrameEncoding encoding = FrameEncoding::kRaw;
  std::string writer_host;  // writer identity (writer_identity.hpp)
  std::int64_t writer_pid = 0;
  std::int64_t writer_start_ns = 0;
  std::vector<std::uint8_t> data;  // receiving side
  // Sending side: FramePublisher::publish() sends these bytes when set (no copy), else `data`.
  const std::uint8_t* borrowed = nullptr;
  std::size_t borrowed_size = 0;
};

// Skeleton ids used by mvpd. A PoseFrame's skeleton_id names one of these.
inline constexpr std::uint32_t kSkeletonPanoptic15 = 1;
inline constexpr std::uint32_t kSkeletonShelf14 = 2;

// The 15 CMU Panoptic joints MvP predicts (neck, nose, mid-hip, left arm, left leg, right arm,
// right leg) with their bones.
Skeleton panoptic15_skeleton(const std::string& rig);
// The 14 Shelf/Campus joints (ankles to head top) the model converts to for those data sets.
Skeleton shelf14_skeleton(const std::string& rig);

}  // namespace mvpd::transport
