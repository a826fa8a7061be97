#include "convert.hpp"

#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>

namespace mvpd::transport::detail {

static_assert(sizeof(Joint) == sizeof(mvpd_msgs_msg_dds__Joint_) &&
                  std::is_trivially_copyable_v<Joint>,
              "Joint must keep the wire layout of Joint_ (four floats) for the memcpy below");

namespace {
char* borrow(const std::string& s) {
  return const_cast<char*>(s.c_str());
}
}  // namespace

void to_wire(const PoseFrame& f, PoseScratch& scratch, mvpd_msgs_msg_dds__PoseFrame_& out) {
  std::size_t total_joints = 0;
  for (const auto& p : f.persons) total_joints += p.joints.size();
  scratch.persons.resize(f.persons.size());
  scratch.joints.resize(total_joints);
  std::size_t next = 0;
  for (std::size_t i = 0; i < f.persons.size(); ++i) {
    const Person& p = f.persons[i];
    auto& w = scratch.persons[i];
    w.score = p.score;
    w.id = p.id;
    w.state = static_cast<uint8_t>(p.state);
    w.age_s = p.age_s;
    w.joints._length = w.joints._maximum = static_cast<uint32_t>(p.joints.size());
    w.joints._buffer = scratch.joints.data() + next;
    w.joints._release = false;
    if (!p.joints.empty()) {
      std::memcpy(scratch.joints.data() + next, p.joints.data(), p.joints.size() * sizeof(Joint));
    }
    next += p.joints.size();
  }
  out.rig = borrow(f.rig);
  out.seq = f.seq;
  out.stamp_ns = f.stamp_ns;
  out.publish_ns = f.publish_ns;
  out.skeleton_id = f.skeleton_id;
  out.persons._length = out.persons._maximum = static_cast<uint32_t>(f.persons.size());
  out.persons._buffer = scratch.persons.data();
  out.persons._release = false;
}

Result<PoseFrame> from_wire(const mvpd_msgs_msg_dds__PoseFrame_& in) {
  // Checked before anything is copied: a refused sample costs nothing.
  for (uint32_t i = 0; i < in.persons._length; ++i) {
    const auto& w = in.persons._buffer[i];
    if (w.state > kMaxTrackState)
      return make_error(ErrorCode::kInvalidInput, "pose frame " + std::to_string(in.seq) +
                                                      ": person " + std::to_string(i) +
                                                      " has unknown track state " +
                                                      std::to_string(w.state) + " (expected 0..3)");
    if (!std::isfinite(w.age_s) || w.age_s < 0)
      return make_error(ErrorCode::kInvalidInput, "pose frame " + std::to_string(in.seq) +
                                                      ": person " + std::to_string(i) +
                                                      " has track age " + std::to_string(w.age_s) +
                                                      " s (expected a finite number >= 0)");
  }
  PoseFrame f;
  f.rig = in.rig ? in.rig : "";
  f.seq = in.seq;
  f.stamp_ns = in.stamp_ns;
  f.publish_ns = in.publish_ns;
  f.skeleton_id = in.skeleton_id;
  f.persons.resize(in.persons._length);
  for (uint32_t i = 0; i < in.persons._length; ++i) {
    const auto& w = in.persons._buffer[i];
    Person& p = f.persons[i];
    p.score = w.score;
    p.id = w.id;
    p.state = static_cast<TrackState>(w.state);
    p.age_s = w.age_s;
    p.joints.resize(w.joints._length);
    if (w.joints._length > 0) {
      std::memcpy(static_cast<void*>(p.joints.data()), w.joints._buffer,
                  w.joints._length * sizeof(Joint));
    }
  }
  return f;
}

void to_wire(const Skeleton& s, SkeletonScratch& scratch, mvpd_msgs_msg_dds__Skeleton_& out) {
  scratch.names.resize(s.joint_names.size());
  for (std::size_t i = 0; i < s.joint_names.size(); ++i)
    scratch.names[i] = borrow(s.joint_names[i]);
  scratch.bones.resize(s.bones.size());
  for (std::size_t i = 0; i < s.bones.size(); ++i) {
    scratch.bones[i].joint_a = s.bones[i].joint_a;
    scratch.bones[i].joint_b = s.bones[i].joint_b;
  }
  out.rig = borrow(s.rig);
  out.skeleton_id = s.skeleton_id;
  out.name = borrow(s.name);
  out.joint_names._length = out.joint_names._maximum = static_cast<uint32_t>(scratch.names.size());
  out.joint_names._buffer = scratch.names.data();
  out.joint_names._release = false;
  out.bones._length = out.bones._maximum = static_cast<uint32_t>(scratch.bones.size());
  out.bones._buffer = scratch.bones.data();
  out.bones._release = false;
}

Skeleton from_wire(const mvpd_msgs_msg_dds__Skeleton_& in) {
  Skeleton s;
  s.rig = in.rig ? in.rig : "";
  s.skeleton_id = in.skeleton_id;
  s.name = in.name ? in.name : "";
  for (uint32_t i = 0; i < in.joint_names._length; ++i) {
    s.joint_names.emplace_back(in.joint_names._buffer[i] ? in.joint_names._buffer[i] : "");
  }
  for (uint32_t i = 0; i < in.bones._length; ++i) {
    s.bones.push_back(Bone{in.bones._buffer[i].joint_a, in.bones._buffer[i].joint_b});
  }
  return s;
}

void to_wire(const PipelineStatus& s, StatusScratch& scratch,
             mvpd_msgs_msg_dds__PipelineStatus_& out) {
  scratch.cameras.resize(s.cameras.size());
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    auto& w = scratch.cameras[i];
    w.name = borrow(s.cameras[i].name);
    w.fps = s.cameras[i].fps;
    w.frames = s.cameras[i].frames;
    w.drops = s.cameras[i].drops;
    w.state = borrow(s.cameras[i].state);
    w.clock_offset_ms = s.cameras[i].clock_offset_ms;
    w.source_host = borrow(s.cameras[i].source_host);
    w.source_pid = s.cameras[i].source_pid;
  }
  out.rig = borrow(s.rig);
  out.stamp_ns = s.stamp_ns;
  out.state = borrow(s.state);
  out.cameras._length = out.cameras._maximum = static_cast<uint32_t>(scratch.cameras.size());
  out.cameras._buffer = scratch.cameras.data();
  out.cameras._release = false;
  out.sync_drops = s.sync_drops;
  out.inference_fps = s.inference_fps;
  out.inference_p50_ms = s.inference_p50_ms;
  out.inference_p99_ms = s.inference_p99_ms;
  out.frames_published = s.frames_published;
  out.publish_drops = s.publish_drops;
}

PipelineStatus from_wire(const mvpd_msgs_msg_dds__PipelineStatus_& in) {
  PipelineStatus s;
  s.rig = in.rig ? in.rig : "";
  s.stamp_ns = in.stamp_ns;
  s.state = in.state ? in.state : "";
  for (uint32_t i = 0; i < in.cameras._length; ++i) {
    const auto& w = in.cameras._buffer[i];
    s.cameras.push_back(CameraStatus{w.name ? w.name : "", w.fps, w.frames, w.drops,
                                     w.state ? w.state : "", w.clock_offset_ms,
                                     w.source_host ? w.source_host : "", w.source_pid});
  }
  s.sync_drops = in.sync_drops;
  s.inference_fps = in.inference_fps;
  s.inference_p50_ms = in.inference_p50_ms;
  s.inference_p99_ms = in.inference_p99_ms;
  s.frames_published = in.frames_published;
  s.publish_drops = in.publish_drops;
  return s;
}

void to_wire(const CameraPreview& p, mvpd_msgs_msg_dds__CameraPreview_& out) {
  out.rig = borrow(p.rig);
  out.camera = borrow(p.camera);
  out.seq = p.seq;
  out.stamp_ns = p.stamp_ns;
  out.width = p.width;
  out.height = p.height;
  out.source_width = p.source_width;
  out.source_height = p.source_height;
  out.jpeg._length = out.jpeg._maximum = static_cast<uint32_t>(p.jpeg.size());
  out.jpeg._buffer = const_cast<uint8_t*>(p.jpeg.data());
  out.jpeg._release = false;
}

Result<CameraPreview> from_wire(const mvpd_msgs_msg_dds__CameraPreview_& in) {
  const std::string camera = in.camera ? in.camera : "";
  auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::kInvalidInput, "camera preview '" + camera + "' (frame set " +
                                                    std::to_string(in.seq) + "): " + why);
  };
  if (camera.empty()) return bad("has no camera name");
  if (in.jpeg._length > kMaxPreviewBytes)
    return bad("image of " + std::to_string(in.jpeg._length) + " bytes exceeds the " +
               std::to_string(kMaxPreviewBytes) + " byte bound");
  if (in.width == 0 || in.height == 0 || in.source_width == 0 || in.source_height == 0)
    return bad("has a zero image or source size");
  CameraPreview p;
  p.rig = in.rig ? in.rig : "";
  p.camera = camera;
  p.seq = in.seq;
  p.stamp_ns = in.stamp_ns;
  p.width = in.width;
  p.height = in.height;
  p.source_width = in.source_width;
  p.source_height = in.source_height;
  p.jpeg.assign(in.jpeg._buffer, in.jpeg._buffer + in.jpeg._length);
  return p;
}

void to_wire(const CameraFrame& f, mvpd_msgs_msg_dds__CameraFrame_& out) {
  out.rig = borrow(f.rig);
  out.camera = borrow(f.camera);
  out.seq = f.seq;
  out.trigger_index = f.trigger_index;
  out.device_ts_ns = f.device_ts_ns;
  out.host_ts_ns = f.host_ts_ns;
  out.publish_ns = f.publish_ns;
  out.width = f.width;
  out.height = f.height;
  out.stride = f.stride;
  out.pixel_format = static_cast<uint8_t>(f.format);
  out.encoding = static_cast<uint8_t>(f.encoding);
  out.writer_host = borrow(f.writer_host);
  out.writer_pid = f.writer_pid;
  out.writer_start_ns = f.writer_start_ns;
  const std::uint8_t* bytes = f.borrowed != nullptr ? f.borrowed : f.data.data();
  const std::size_t size = f.borrowed != nullptr ? f.borrowed_size : f.data.size();
  out.data._length = out.data._maximum = static_cast<uint32_t>(size);
  out.data._buffer = const_cast<uint8_t*>(bytes);
  out.data._release = false;
}

Status from_wire(const mvpd_msgs_msg_dds__CameraFrame_& in, CameraFrame& out) {
  const std::string rig = in.rig ? in.rig : "";
  const std::string camera = in.camera ? in.camera : "";
  auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::kInvalidInput, "camera frame of rig '" + rig + "' camera '" +
                                                    camera + "' (seq " + std::to_string(in.seq) +
                                                    "): " + why);
  };
  if (rig.empty() || camera.empty()) return bad("has no rig or camera name");
  if (in.data._length > kMaxFrameBytes)
    return bad(std::to_string(in.data._length) + " bytes exceed the " +
               std::to_string(kMaxFrameBytes) + " byte bound");
  if (in.width == 0 || in.height == 0 || in.width > 16384 || in.height > 16384)
    return bad("has an image size out of range (1..16384)");
  if (in.pixel_format != static_cast<uint8_t>(FramePixelFormat::kGray8) &&
      in.pixel_format != static_cast<uint8_t>(FramePixelFormat::kBgr8))
    return bad("has an unknown pixel format " + std::to_string(in.pixel_format));
  if (in.encoding != static_cast<uint8_t>(FrameEncoding::kRaw) &&
      in.encoding != static_cast<uint8_t>(FrameEncoding::kJpeg))
    return bad("has an unknown encoding " + std::to_string(in.encoding));
  if (in.encoding == static_cast<uint8_t>(FrameEncoding::kRaw)) {
    const std::uint64_t bpp =
        in.pixel_format == static_cast<uint8_t>(FramePixelFormat::kGray8) ? 1 : 3;
    if (in.stride < in.width * bpp ||
        static_cast<std::uint64_t>(in.stride) * in.height != in.data._length)
      return bad("raw pixels of " + std::to_string(in.data._length) + " bytes do not fill " +
                 std::to_string(in.height) + " rows of stride " + std::to_string(in.stride));
  }
  out.rig = rig;
  out.camera = camera;
  out.seq = in.seq;
  out.trigger_index = in.trigger_index;
  out.device_ts_ns = in.device_ts_ns;
  out.host_ts_ns = in.host_ts_ns;
  out.publish_ns = in.publish_ns;
  out.width = in.width;
  out.height = in.height;
  out.stride = in.stride;
  out.format = static_cast<FramePixelFormat>(in.pixel_format);
  out.encoding = static_cast<FrameEncoding>(in.encoding);
  out.writer_host = in.writer_host ? in.writer_host : "";
  out.writer_pid = in.writer_pid;
  out.writer_start_ns = in.writer_start_ns;
  out.data.assign(in.data._buffer, in.data._buffer + in.data._length);  // keeps capacity
  out.borrowed = nullptr;
  out.borrowed_size = 0;
  return {};
}

}  // namespace mvpd::transport::detail
