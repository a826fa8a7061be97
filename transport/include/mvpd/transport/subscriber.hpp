// Receiving the pose stream: PoseReader (pull, blocking with timeout) and PoseSubscriber (a
// thread that calls your function for each frame). Both are what the installed client library
// (find_package(mvpd), target mvpd::client) offers; see docs/transport.md for an example.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/types.hpp"
#include "mvpd/transport/writer_identity.hpp"

namespace mvpd::transport {

struct ReceivedFrame {
  PoseFrame frame;
  std::int64_t receive_ns = 0;  // monotonic_ns() when the frame was taken from DDS
};

// Which topics a reader subscribes to. The pose topic is always read.
struct ReaderTopics {
  bool skeleton = true;
  bool status = false;
  bool preview = false;  // camera previews (Options::preview_topic, keyed by camera)
};

class PoseReader {
 public:
  // Creates a participant and readers with the same QoS as the publisher side of `options`
  // (a best-effort reader also matches a reliable publisher; a reliable one only a reliable
  // publisher). Blocking and errors as PosePublisher::create().
  static Result<std::unique_ptr<PoseReader>> create(const Options& options,
                                                    ReaderTopics topics = {});
  ~PoseReader();
  PoseReader(const PoseReader&) = delete;
  PoseReader& operator=(const PoseReader&) = delete;

  // Takes the oldest unread frame, waiting up to `timeout` for one. Returns nullopt when the
  // timeout passed or interrupt() was called. Call from one thread at a time. A frame the C++
  // types cannot hold (a person with an unknown track state, a non-finite or negative age_s) is
  // dropped, counted in rejected_frames() and logged (the first and every 1000th), never
  // returned.
  // Errors: kResourceExhausted when DDS is out of resources, kInternal for other DDS failures.
  Result<std::optional<ReceivedFrame>> take_frame(std::chrono::nanoseconds timeout);
  // The latest skeleton (TRANSIENT_LOCAL, so one published before this reader existed arrives
  // too), waiting up to `timeout`. nullopt on timeout/interrupt. One thread at a time.
  Result<std::optional<Skeleton>> take_skeleton(std::chrono::nanoseconds timeout);
  // The next status sample, waiting up to `timeout`. Needs ReaderTopics::status.
  Result<std::optional<PipelineStatus>> take_status(std::chrono::nanoseconds timeout);

  // The next camera preview (of any camera), waiting up to `timeout`. Needs
  // ReaderTopics::preview. A preview over kMaxPreviewBytes or without a camera name is dropped
  // and counted in rejected_previews(). KEEP_LAST 1 per camera: a reader that falls behind gets
  // each camera's newest image only.
  Result<std::optional<CameraPreview>> take_preview(std::chrono::nanoseconds timeout);

  // Waits up to `timeout` until any subscribed topic has data. Returns false on timeout or after
  // interrupt(). Use it with take_*(0) to serve several topics from one thread.
  Result<bool> wait(std::chrono::nanoseconds timeout);

  // Wakes a take_*() blocked in another thread (it returns nullopt) and makes later calls return
  // at once. Thread-safe and cheap; not async-signal-safe (call it from a signal-waiting thread).
  void interrupt();

  bool interrupted() const;

  // Pose frames refused since create() (see take_frame()). Thread-safe.
  std::uint64_t rejected_frames() const;

  // Previews refused since create() (see take_preview()). Thread-safe.
  std::uint64_t rejected_previews() const;

  // Pose writers currently matched.
  int matched_publishers() const;
  // The identities (host, pid, rig: the writer's user data) of the matched pose writers that
  // announce one; writers of other programs are left out. Non-blocking. Thread-safe.
  std::vector<WriterIdentity> matched_writers() const;

  struct Impl;

 private:
  explicit PoseReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Calls `on_frame` for every pose frame and `on_skeleton` for every skeleton, on a thread it owns,
// from construction until destruction. The callbacks run one at a time on that thread (an
// exception they throw is logged and dropped). A slow callback makes DDS drop this subscriber's
// oldest frames per the QoS history depth; it never slows the publisher down.
class PoseSubscriber {
 public:
  using FrameCallback = std::function<void(const ReceivedFrame&)>;
  using SkeletonCallback = std::function<void(const Skeleton&)>;

  // Errors as PoseReader::create(); no thread is started on error.
  static Result<std::unique_ptr<PoseSubscriber>> create(const Options& options,
                                                        FrameCallback on_frame,
                                                        SkeletonCallback on_skeleton = {});
  // Stops and joins the thread; blocks while a callback is running.
  ~PoseSubscriber();
  PoseSubscriber(const PoseSubscriber&) = delete;
  PoseSubscriber& operator=(const PoseSubscriber&) = delete;

 private:
  PoseSubscriber(std::unique_ptr<PoseReader> reader, FrameCallback on_frame,
                 SkeletonCallback on_skeleton);
  void run();

  std::unique_ptr<PoseReader> reader_;
  FrameCallback on_frame_;
  SkeletonCallback on_skeleton_;
  std::thread thread_;
};

}  // namespace mvpd::transport
