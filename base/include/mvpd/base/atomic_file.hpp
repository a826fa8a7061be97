// Writing an output file so that readers never see half of it: the bytes go to a temporary file
// beside the target (same directory, so rename(2) is atomic), are flushed and fsync'ed, and then
// replace the target in one rename. A failure leaves the old target untouched and removes the
// temporary. Used for every file the tools write whole (reports, checkpoints, rig YAML, JSON).
// Blocking (file I/O); thread-safe for distinct targets.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "mvpd/base/result.hpp"

namespace mvpd {

// Writes `contents` to `path` atomically. Errors: kIo naming the file and the failing step.
Status write_file_atomically(const std::string& path, std::string_view contents);

// For producers that stream (large checkpoints): `write` receives the temporary path, writes it
// completely, and returns its status; on success the temporary replaces `path`.
// Errors: whatever `write` returns, or kIo from the rename, naming `path`.
Status replace_file_atomically(const std::string& path,
                               const std::function<Status(const std::string& tmp_path)>& write);

}  // namespace mvpd
