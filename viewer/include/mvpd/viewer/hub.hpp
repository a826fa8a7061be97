// ViewerHub: the DDS side of `mvpctl view`. One owned thread takes pose frames, the skeleton,
// status samples and camera previews from a PoseReader, turns each into its JSON message
// (messages.hpp) and hands it to a sink, which must only enqueue (the HTTP server's broadcast to
// its bounded per-client queues). It keeps what a browser that connects later needs: the
// skeleton, the latest status and the latest preview image of each camera.
//
// The hub never blocks DDS: the reader's QoS is the rig's (best effort or reliable KEEP_LAST, which
// never throttles the publisher), and the thread's work per sample is a JSON encoding plus the
// sink's enqueue.
//
// Thread context: create() and the destructor from the owner's thread; the sink is called on the
// hub's thread only; latest_*() and counters() from any thread (an HTTP worker).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/types.hpp"

namespace mvpd::transport {
class PoseReader;
}

namespace mvpd::viewer {

struct HubCounters {
  std::uint64_t frames = 0;        // pose frames taken
  std::uint64_t skeletons = 0;     // skeleton samples taken
  std::uint64_t statuses = 0;      // status samples taken
  std::uint64_t previews = 0;      // preview images taken
  std::uint64_t rejected = 0;      // pose frames and previews the reader refused
  std::uint64_t persons_last = 0;  // persons in the latest frame
};

class ViewerHub {
 public:
  // The sink gets every message, on the hub's thread. It must not block (enqueue only).
  using Sink = std::function<void(const std::string& message)>;

  // Subscribes to the pose, skeleton, status and preview topics of `options` and starts the
  // thread. Blocking: participant creation. Errors: those of PoseReader::create().
  static Result<std::unique_ptr<ViewerHub>> create(const transport::Options& options, Sink sink);
  // Interrupts the reader and joins the thread (blocks while a sink call is running).
  ~ViewerHub();
  ViewerHub(const ViewerHub&) = delete;
  ViewerHub& operator=(const ViewerHub&) = delete;

  // The messages a newly connected browser needs first, as a JSON array text: the skeleton (when
  // one arrived), the latest status, one preview message per camera that has sent an image.
  std::string snapshot_json() const;
  // The latest JPEG of `camera`, or nullopt. Copies under a lock (a few tens of kB).
  std::optional<std::vector<std::uint8_t>> latest_preview(const std::string& camera) const;

  HubCounters counters() const;

 private:
  ViewerHub(std::unique_ptr<transport::PoseReader> reader, Sink sink);
  void run();

  std::unique_ptr<transport::PoseReader> reader_;
  Sink sink_;

  mutable std::mutex mutex_;  // guards the fields below
  std::string skeleton_message_;
  std::string status_message_;
  struct Preview {
    std::string message;
    std::vector<std::uint8_t> jpeg;
  };
  std::map<std::string, Preview> previews_;  // by camera; bounded by the rig's cameras in practice
  std::size_t max_cameras_ = 256;            // previews of further names are not kept

  std::atomic<std::uint64_t> frames_{0}, skeletons_{0}, statuses_{0}, previews_taken_{0},
      persons_last_{0};
  std::thread thread_;  // last: started when everything above exists
};

}  // namespace mvpd::viewer
