// PreviewPublisher: writes camera preview images (CameraPreview, a downscaled JPEG per camera) to
// the preview topic. The daemon creates one only when the rig enables service.preview; readers
// take previews through PoseReader (ReaderTopics::preview).
#pragma once

#include <cstdint>
#include <memory>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/types.hpp"

namespace mvpd::transport {

class PreviewPublisher {
 public:
  // Creates a participant on options.domain and a writer on options.preview_topic: best effort,
  // KEEP_LAST 1 per camera (the topic is keyed by camera name), volatile.
  // Blocking: participant creation (tens of ms). Errors as PosePublisher::create().
  static Result<std::unique_ptr<PreviewPublisher>> create(const Options& options);
  ~PreviewPublisher();
  PreviewPublisher(const PreviewPublisher&) = delete;
  PreviewPublisher& operator=(const PreviewPublisher&) = delete;

  // Publishes one image. Best effort: never waits for a reader (the JPEG is serialised and handed
  // to the socket, fragmented when larger than a datagram). Thread-safe (serialised internally).
  // Errors: kInvalidInput for an image over kMaxPreviewBytes or an empty camera name (nothing is
  // sent), kResourceExhausted when DDS is out of resources, kInternal for other DDS failures.
  Status publish(const CameraPreview& preview);

  // Preview readers currently matched. Thread-safe.
  int matched_subscribers() const;
  // Images written since create(). Thread-safe.
  std::uint64_t published() const;

  struct Impl;

 private:
  explicit PreviewPublisher(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvpd::transport
