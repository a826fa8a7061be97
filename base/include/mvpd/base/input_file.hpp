// Input hygiene: the one place where the tools open a file a user named for reading.
//
// Every file read from outside goes through open_input_file / read_input_file, which
//   - opens with O_RDONLY | O_NONBLOCK | O_CLOEXEC, so a FIFO without a writer never blocks the
//     open (a plain open() of one waits forever),
//   - fstat()s the descriptor and accepts only a regular file: a directory, FIFO, character or
//     block device (/dev/zero, /dev/urandom) or socket is refused with one sentence naming the file
//     and what it is, before a single byte is read,
//   - refuses a file larger than the limit for its kind (below), and reads no more than that
//     limit even if the file grows while it is read, so no input makes a tool allocate gigabytes.
// Camera device paths (V4L2) are the only non-regular files the tools open; they go through the
// V4L2 system-call seam in capture/, not through here.
//
// Errors: kNotFound when the path does not exist (or a directory on the way is missing),
// kInvalidInput for everything else (not a regular file, too large, permission denied, read
// failure) — the user must fix the path. Messages start with the path.
//
// Thread safety: the functions are reentrant; each call owns its descriptor. They block only on
// reading a regular file.
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/base/result.hpp"
#include "mvpd/base/unique_fd.hpp"

namespace mvpd {

// The kinds of input file and the most bytes a tool accepts for each. Limits are generous for
// real files (largest known file of the kind x >= 10) and small enough that reading one is
// harmless:
//
//   kind                  limit     largest real file seen
//   kRigYaml              16 MiB    rig with inline calibration of 31 cameras: ~40 KiB
//   kCalibration          64 MiB    Panoptic calibration JSON (~500 cameras): ~1 MiB
//   kModelConfig          16 MiB    official MvP config YAML: ~5 KiB
//   kEvaluationInput      2 GiB     frames JSON of a long Panoptic sequence: ~300 MiB
//   kRecordingManifest    16 MiB    recording.json: ~2 KiB
//   kRecordingIndex       2 GiB     index.jsonl of a day at 25 Hz (2.2 M lines): ~1 GiB
//   kRecordingData        16 TiB    one camera's frames back to back (only opened, pread)
//   kCheckpoint           16 GiB    official MvP ResNet-50 checkpoint: ~700 MiB
//   kTrainingConfig       16 MiB    training YAML: ~2 KiB
//   kDatasetAnnotation    1 GiB     Panoptic hdPose3d JSON of one frame: ~10 KiB
//   kTextState            64 MiB    trainer state/metrics files: ~1 MiB
//   kDdsConfig            16 MiB    Cyclone DDS XML (checked only; Cyclone reads it): ~2 KiB
//   kImage                256 MiB   an input image (PNG/JPEG, decoded from memory): 8K PNG ~100 MiB
enum class InputKind {
  kRigYaml,
  kCalibration,
  kModelConfig,
  kEvaluationInput,
  kRecordingManifest,
  kRecordingIndex,
  kRecordingData,
  kCheckpoint,
  kTrainingConfig,
  kDatasetAnnotation,
  kTextState,
  kDdsConfig,
  kImage,
};

// Limit in bytes for `kind` (the table above).
std::uint64_t input_size_limit(InputKind kind);
// Human name of the kind for messages ("rig YAML", "checkpoint", ...).
const char* input_kind_name(InputKind kind);

// An open regular file: its descriptor (blocking mode restored) and its size when opened.
struct InputFile {
  UniqueFd fd;
  std::uint64_t size = 0;
};

// Opens `path` for reading if it is a regular file no larger than the limit of `kind`.
// Non-blocking for FIFOs and devices (refused after fstat, never read). Errors as above.
Result<InputFile> open_input_file(const std::string& path, InputKind kind);

// open_input_file, then reads the whole file (at most the kind's limit). Blocks on disk I/O.
Result<std::string> read_input_file(const std::string& path, InputKind kind);

// Only the checks of open_input_file (exists, regular, within the limit); for readers that open
// the file themselves afterwards (a third-party library taking a path). The file is opened and
// closed again, so a FIFO is never waited on.
Status check_input_file(const std::string& path, InputKind kind);

// What `mode` (st_mode) is, for messages: "a directory", "a FIFO (named pipe)", ...
std::string describe_file_type(unsigned mode);

}  // namespace mvpd
