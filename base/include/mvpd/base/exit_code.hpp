// The one table from ErrorCode to a process exit status, used by every mvpd binary (mvpd,
// mvpctl, mvpctl-model). docs/architecture.md ("Errors") prints the same table.
//
//   code                 exit  meaning for the user
//   kInvalidInput         2    fix the input (configuration, calibration, checkpoint, flags)
//   kNotFound             2    a named file, key or device does not exist
//   kIo                   1    the system failed a read or write: retry, check the disk
//   kUnavailable          1    a device or peer is gone or busy (a camera, a DDS peer)
//   kTimeout              1    a bounded wait ran out (GVCP, DDS, a frame that never came)
//   kCancelled            0    stopped on request (SIGINT/SIGTERM): a clean shutdown
//   kResourceExhausted    1    out of memory (host or GPU) or another finite resource
//   kInternal             1    a bug or an unclassified dependency failure
#pragma once

#include "mvpd/base/result.hpp"

namespace mvpd {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // runtime failure: the input may be fine
inline constexpr int kExitBadInput = 2;  // the user must fix an input or a flag

constexpr int exit_status(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::kInvalidInput:
    case ErrorCode::kNotFound:
      return kExitBadInput;
    case ErrorCode::kCancelled:
      return kExitOk;
    case ErrorCode::kIo:
    case ErrorCode::kUnavailable:
    case ErrorCode::kTimeout:
    case ErrorCode::kResourceExhausted:
    case ErrorCode::kInternal:
      return kExitFailure;
  }
  return kExitFailure;
}

inline int exit_status(const Error& error) noexcept {
  return exit_status(error.code);
}

// A short name for logs and JSON ("invalid_input", "timeout", ...).
constexpr const char* to_string(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::kInvalidInput:
      return "invalid_input";
    case ErrorCode::kNotFound:
      return "not_found";
    case ErrorCode::kIo:
      return "io";
    case ErrorCode::kUnavailable:
      return "unavailable";
    case ErrorCode::kTimeout:
      return "timeout";
    case ErrorCode::kCancelled:
      return "cancelled";
    case ErrorCode::kResourceExhausted:
      return "resource_exhausted";
    case ErrorCode::kInternal:
      return "internal";
  }
  return "internal";
}

}  // namespace mvpd
