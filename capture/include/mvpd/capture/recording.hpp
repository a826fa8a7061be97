// Recordings: what `mvpctl record` writes and `source: replay` reads (format: docs/recording.md).
//
//   DIR/recording.json   manifest: cameras (name, size, pixel format, codec, data file), rig name
//   DIR/rig.yaml         the resolved rig (calibration inline), for replay rigs to point at
//   DIR/<camera>.png.bin / <camera>.mjpeg   per camera, encoded frames appended back to back
//   DIR/index.jsonl      one line per frame set: per-camera seq, timestamps, offset, size and
//                        CRC-32 of the frame's bytes (recordings made before checksums: none)
//
// Written incrementally and in an order that survives SIGKILL: a set's frame bytes are appended
// before its index line, and each index line goes out in a single write(). A reader stops at the
// last complete line whose frames are all inside their data files, so a killed recorder leaves a
// recording readable up to its last complete set. fdatasync() runs about once a second (power
// loss loses at most that much).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/base/unique_fd.hpp"
#include "mvpd/capture/frame.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/source.hpp"

namespace mvpd::capture {

enum class Codec { kPng, kMjpeg };  // PNG is lossless (bit-exact replay); MJPEG is lossy
const char* to_string(Codec codec);
Result<Codec> parse_codec(const std::string& name);

// A PNG's signature and IHDR header declaring exactly width x height pixels; checked on every
// recorded frame before it is decoded (a small file can declare a huge image). kInvalidInput
// with the declared and expected sizes. Pure, thread-safe.
Status check_png_header(const std::uint8_t* data, std::size_t size, int width, int height);

struct RecordedCamera {
  std::string name;
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kBgr8;
  Codec codec = Codec::kPng;
  std::string file;  // relative to the recording directory
};

struct RecordedFrame {
  std::uint64_t seq = 0;
  std::int64_t device_ts_ns = 0;
  std::int64_t host_ts_ns = 0;
  std::uint64_t offset = 0;
  std::uint32_t size = 0;
  bool has_crc = false;     // false for recordings made before the index carried checksums
  std::uint32_t crc32 = 0;  // zlib crc32 of the `size` encoded bytes at `offset`
};

struct RecordedSet {
  std::uint64_t source_index = 0;  // FrameSet::index when it was recorded
  std::int64_t timestamp_ns = 0;
  std::int64_t skew_ns = 0;
  std::vector<RecordedFrame> frames;     // one per camera
  std::vector<PersonPose> ground_truth;  // synthetic rigs
};

// A recording opened for reading: manifest and index are parsed and checked when opened.
class Recording {
 public:
  // Errors (kInvalidInput / kNotFound, one sentence naming the file and line or frame): missing
  // files, malformed manifest or index lines, frames pointing outside their data file before the
  // tail. A truncated tail (partial last line, frames past the end of a data file: a killed
  // recorder) is not an error: the sets before it are kept and truncation_note() says what was cut.
  static Result<Recording> open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const std::string& rig_name() const { return rig_name_; }
  const std::vector<RecordedCamera>& cameras() const { return cameras_; }
  const std::vector<RecordedSet>& sets() const { return sets_; }
  const std::string& truncation_note() const { return truncation_; }
  // True when every frame of the index carries a CRC-32 (recordings made since checksums were
  // added); false for older ones, whose frames are read without a checksum check.
  bool has_checksums() const { return has_checksums_; }
  int camera_index(const std::string& name) const;  // -1 if absent

  // Decodes frame `set` of camera `camera` into `out` (width*height*bpp bytes, packed rows).
  // Reads with pread on its own descriptor: one Recording per thread. The frame's bytes are
  // checked against the index's CRC-32 when it has one (a mismatch is kInvalidInput, corrupt
  // data). Errors: kIo (the read system call failed) / kInvalidInput (corrupt data: checksum,
  // truncated file, undecodable PNG/JPEG) naming the file and frame.
  Status read_frame(int camera, std::size_t set, std::uint8_t* out, std::size_t out_bytes);

  Recording() = default;

 private:
  std::string dir_;
  std::string rig_name_;
  std::vector<RecordedCamera> cameras_;
  std::vector<RecordedSet> sets_;
  std::string truncation_;
  bool has_checksums_ = false;
  std::vector<UniqueFd> fds_;
  std::vector<std::uint8_t> scratch_;
};

struct RecorderOptions {
  Codec codec = Codec::kPng;
  int jpeg_quality = 90;
  int png_compression = 1;       // zlib level: fast, still lossless
  double sync_interval_s = 1.0;  // fdatasync period
};

// Writes frame sets into a new directory. Not thread-safe: one consumer thread calls write().
class Recorder {
 public:
  // Creates DIR (which must not exist or be empty), the manifest and rig.yaml. `rig_yaml` is the
  // text stored as rig.yaml. Errors: kIo/kInvalidInput naming the path.
  static Result<std::unique_ptr<Recorder>> create(const std::string& dir,
                                                  const std::string& rig_name,
                                                  const std::string& rig_yaml,
                                                  const std::vector<std::string>& camera_names,
                                                  const std::vector<FrameGeometry>& geometry,
                                                  const RecorderOptions& options);
  ~Recorder();

  // Encodes and appends one set (cameras encoded in parallel), with the persons shown in it when
  // the caller has them (a GroundTruthSource of synthetic rigs; nullptr: none recorded).
  // Blocking (disk I/O).
  Status write(const FrameSet& set, const std::vector<PersonPose>* ground_truth = nullptr);
  // Flushes and syncs everything. Called by the destructor too.
  Status finish();
  std::uint64_t sets_written() const { return sets_; }
  std::uint64_t bytes_written() const { return bytes_; }

 private:
  Recorder() = default;
  Status encode(const FrameSet& set, std::size_t camera);
  void worker();
  std::string dir_;
  RecorderOptions options_;
  std::vector<RecordedCamera> cameras_;
  std::vector<UniqueFd> fds_;
  std::vector<std::uint64_t> offsets_;
  UniqueFd index_fd_;
  std::uint64_t sets_ = 0;
  std::uint64_t bytes_ = 0;
  std::int64_t last_sync_ns_ = 0;
  std::vector<std::vector<std::uint8_t>> encoded_;
  std::string line_;
  bool finished_ = false;
  // Encoders: the cameras of a set are encoded in parallel by the calling thread and these
  // owned workers (one fewer than min(cameras, cores)), joined by the destructor.
  std::vector<std::thread> workers_;
  std::mutex work_mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::uint64_t generation_ = 0;
  std::size_t next_camera_ = 0, pending_ = 0;
  const FrameSet* current_ = nullptr;
  std::vector<std::string> errors_;
  bool quit_ = false;
};

}  // namespace mvpd::capture
