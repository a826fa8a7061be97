// The viewer's stream: each DDS sample the page needs as one JSON text (a "message" of the
// server-to-browser stream; docs/viewer.md lists the fields). Joints are compact: a flat array
// [x, y, z, confidence, ...] per person, metres rounded to 0.1 mm, confidence to 0.001.
//
// Pure functions; thread-safe; never fail (non-finite numbers become null).
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/transport/types.hpp"

namespace mvpd::viewer {

// {"type": "frame", "seq", "stamp_ns", "publish_ns", "receive_ns", "skeleton_id",
//  "persons": [{"id", "state", "score", "age_s", "joints": [...]}]}
// receive_ns: when the viewer took it from DDS (same clock as stamp_ns only on the same host).
std::string frame_json(const transport::PoseFrame& frame, std::int64_t receive_ns);

// {"type": "skeleton", "skeleton_id", "name", "joint_names": [...], "bones": [[a, b], ...]}
std::string skeleton_json(const transport::Skeleton& skeleton);

// {"type": "status", "state", "cameras": [{"name", "fps", "frames", "drops"}], "sync_drops",
//  "inference_fps", "inference_p50_ms", "inference_p99_ms", "frames_published", "publish_drops"}
std::string status_json(const transport::PipelineStatus& status);

// {"type": "preview", "camera", "seq", "stamp_ns", "width", "height", "source_width",
//  "source_height", "bytes"}: the image itself is fetched from /preview/<camera>.jpg.
std::string preview_json(const transport::CameraPreview& preview);

}  // namespace mvpd::viewer
