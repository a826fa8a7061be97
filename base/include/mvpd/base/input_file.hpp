// Input hygiene: the one place where the tools open a file a user named for reading.
//
// Every file read from outside goes through open_input_file / read_input_file, which
//   - opens with O_RDONLY | O_NONBLOCK | O_CLOEXEC, so a FIFO without a writer never blocks the
//     open (a plain open() of one waits forever),
//   - fstat()s the descriptor and accepts only a regular file: a directory, FIFO, character or
//     block device (/dev/zero, /dev/urandom) or socket is refused with one sentence naming the file
//     and what it is, before a single byte is read,
//   - refuses a file larger than the caller's limit for its kind (InputLimits, below), and reads no
//     more than that limit even if the file grows while it is read, so no input makes a tool
//     allocate gigabytes.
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

// What a caller accepts for one kind of input file: the name its messages use and the most bytes
// it reads. Each module declares the limits of the files it reads beside its reader (e.g.
// kCheckpointInput in mvpd/inference/model/checkpoint_index.hpp): generous for real files (the
// largest known file of the kind x >= 10) and small enough that reading one is harmless.
struct InputLimits {
  const char* name;         // "rig YAML", "checkpoint", ...: messages say "a rig YAML"
  std::uint64_t max_bytes;  // a larger file is refused from its size, unread
};

// An open regular file: its descriptor (blocking mode restored) and its size when opened.
struct InputFile {
  UniqueFd fd;
  std::uint64_t size = 0;
};

// Opens `path` for reading if it is a regular file no larger than `limits.max_bytes`.
// Non-blocking for FIFOs and devices (refused after fstat, never read). Errors as above.
Result<InputFile> open_input_file(const std::string& path, const InputLimits& limits);

// open_input_file, then reads the whole file (at most the limit). Blocks on disk I/O.
Result<std::string> read_input_file(const std::string& path, const InputLimits& limits);

// Only the checks of open_input_file (exists, regular, within the limit); for readers that open
// the file themselves afterwards (a third-party library taking a path). The file is opened and
// closed again, so a FIFO is never waited on.
Status check_input_file(const std::string& path, const InputLimits& limits);

// What `mode` (st_mode) is, for messages: "a directory", "a FIFO (named pipe)", ...
std::string describe_file_type(unsigned mode);

}  // namespace mvpd
