// The one classifier for GLib/Aravis errors (GError) in capture: every GError site of the GigE
// source goes through it, so that an error's code says what the caller can do about it. By
// domain and code:
//   ARV_DEVICE_ERROR_TIMEOUT, G_IO_ERROR_TIMED_OUT                    -> kTimeout
//   other G_IO_ERROR codes (sockets, files)                            -> kIo
//   ARV_DEVICE_ERROR_NOT_FOUND                                          -> kNotFound
//   a GenICam feature or value the user's settings ask for and the camera refuses
//   (ARV_GC_ERROR_*, ARV_DEVICE_ERROR_WRONG_FEATURE / FEATURE_NOT_FOUND / INVALID_PARAMETER,
//   PROTOCOL_ERROR_INVALID_PARAMETER / WRITE_PROTECT / NOT_IMPLEMENTED) -> kInvalidInput
//   protocol, transfer, controller and connection errors, other domains -> kUnavailable
// So a network hiccup (a GVCP timeout) is a runtime failure (exit 1), never "bad config" (2).
// Private to capture (not installed). Pure; thread-safe.
#pragma once

#include <glib.h>

#include <string>

#include "mvpd/base/result.hpp"

namespace mvpd::capture {

ErrorCode classify_gerror(const GError* error);

// The Error for `error` ("<context>: <GError message>", code by classify_gerror), freeing it and
// clearing the pointer. A null `error` gives kInternal.
Error take_gerror(GError*& error, const std::string& context);

}  // namespace mvpd::capture
