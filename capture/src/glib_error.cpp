#include "glib_error.hpp"

#include <arv.h>
#include <gio/gio.h>

namespace mvpd::capture {

ErrorCode classify_gerror(const GError* error) {
  if (error == nullptr) return ErrorCode::kInternal;
  if (error->domain == G_IO_ERROR) {
    return error->code == G_IO_ERROR_TIMED_OUT ? ErrorCode::kTimeout : ErrorCode::kIo;
  }
  if (error->domain == ARV_GC_ERROR) return ErrorCode::kInvalidInput;
  if (error->domain == ARV_DEVICE_ERROR) {
    switch (error->code) {
      case ARV_DEVICE_ERROR_TIMEOUT:
        return ErrorCode::kTimeout;
      case ARV_DEVICE_ERROR_NOT_FOUND:
        return ErrorCode::kNotFound;
      case ARV_DEVICE_ERROR_WRONG_FEATURE:
      case ARV_DEVICE_ERROR_FEATURE_NOT_FOUND:
      case ARV_DEVICE_ERROR_INVALID_PARAMETER:
      case ARV_DEVICE_ERROR_PROTOCOL_ERROR_INVALID_PARAMETER:
      case ARV_DEVICE_ERROR_PROTOCOL_ERROR_WRITE_PROTECT:
      case ARV_DEVICE_ERROR_PROTOCOL_ERROR_NOT_IMPLEMENTED:
        return ErrorCode::kInvalidInput;
      default:
        return ErrorCode::kUnavailable;
    }
  }
  return ErrorCode::kUnavailable;
}

Error take_gerror(GError*& error, const std::string& context) {
  const ErrorCode code = classify_gerror(error);
  std::string message = context + ": " + (error != nullptr ? error->message : "unknown error");
  g_clear_error(&error);
  return make_error(code, message);
}

}  // namespace mvpd::capture
