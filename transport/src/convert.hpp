// Conversions between the plain C++ types and the idlc-generated C types. to_wire() points the C
// struct into the C++ object and a scratch buffer (no allocation once the scratch has grown);
// from_wire() copies out of a (loaned) C sample. A received pose frame is validated first: a value
// the C++ types cannot hold (an unknown track state, a non-finite or negative track age) makes
// it kInvalidInput, naming the frame and person, and PoseReader drops and counts it.
#pragma once

#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/types.hpp"
#include "mvpd_msgs.h"

namespace mvpd::transport::detail {

struct PoseScratch {
  std::vector<mvpd_msgs_msg_dds__Person_> persons;
  std::vector<mvpd_msgs_msg_dds__Joint_> joints;
};
// `out` borrows from `frame` and `scratch`: use it before either changes.
void to_wire(const PoseFrame& frame, PoseScratch& scratch, mvpd_msgs_msg_dds__PoseFrame_& out);
Result<PoseFrame> from_wire(const mvpd_msgs_msg_dds__PoseFrame_& in);

struct SkeletonScratch {
  std::vector<char*> names;
  std::vector<mvpd_msgs_msg_dds__Bone_> bones;
};
void to_wire(const Skeleton& skeleton, SkeletonScratch& scratch, mvpd_msgs_msg_dds__Skeleton_& out);
Skeleton from_wire(const mvpd_msgs_msg_dds__Skeleton_& in);

struct StatusScratch {
  std::vector<mvpd_msgs_msg_dds__CameraStatus_> cameras;
};
void to_wire(const PipelineStatus& status, StatusScratch& scratch,
             mvpd_msgs_msg_dds__PipelineStatus_& out);
PipelineStatus from_wire(const mvpd_msgs_msg_dds__PipelineStatus_& in);

// `out` borrows from `preview` (no copy of the JPEG bytes).
void to_wire(const CameraPreview& preview, mvpd_msgs_msg_dds__CameraPreview_& out);
// kInvalidInput for an image over kMaxPreviewBytes, an empty camera name or a zero size.
Result<CameraPreview> from_wire(const mvpd_msgs_msg_dds__CameraPreview_& in);

// `out` borrows from `frame` (no copy of the pixels).
void to_wire(const CameraFrame& frame, mvpd_msgs_msg_dds__CameraFrame_& out);
// Validates and copies into `out` (reusing its buffer). kInvalidInput for a sample the reader
// refuses: no rig or camera, an unknown format or encoding, a size out of range, raw pixels
// that do not match width x height x stride, more than kMaxFrameBytes.
Status from_wire(const mvpd_msgs_msg_dds__CameraFrame_& in, CameraFrame& out);

}  // namespace mvpd::transport::detail
