#include "dds_error.hpp"

#include <string>

namespace mvpd::transport::detail {

Error classify_dds(dds_return_t rc, std::string_view context, DdsInput input,
                   std::string_view detail) {
  const bool user = input == DdsInput::kUserConfig;
  ErrorCode code = ErrorCode::kInternal;
  switch (rc) {
    case DDS_RETCODE_TIMEOUT:
      code = ErrorCode::kTimeout;
      break;
    case DDS_RETCODE_OUT_OF_RESOURCES:
    case DDS_RETCODE_NOT_ENOUGH_SPACE:
      code = ErrorCode::kResourceExhausted;
      break;
    case DDS_RETCODE_OUT_OF_RANGE:
    case DDS_RETCODE_BAD_PARAMETER:
    case DDS_RETCODE_UNSUPPORTED:
    case DDS_RETCODE_INCONSISTENT_POLICY:
    case DDS_RETCODE_IMMUTABLE_POLICY:
      code = user ? ErrorCode::kInvalidInput : ErrorCode::kInternal;
      break;
    case DDS_RETCODE_ERROR:
      // Cyclone's generic failure: a rejected configuration when the user's XML was the input,
      // a network problem (no usable interface, ports taken) when joining a domain.
      code = user                          ? ErrorCode::kInvalidInput
             : input == DdsInput::kNetwork ? ErrorCode::kUnavailable
                                           : ErrorCode::kInternal;
      break;
    case DDS_RETCODE_NOT_ENABLED:
    case DDS_RETCODE_NO_DATA:
    case DDS_RETCODE_NOT_ALLOWED_BY_SECURITY:
    case DDS_RETCODE_TRY_AGAIN:
    case DDS_RETCODE_INTERRUPTED:
    case DDS_RETCODE_HOST_NOT_FOUND:
    case DDS_RETCODE_NO_NETWORK:
    case DDS_RETCODE_NO_CONNECTION:
      // The entity or peer is not (yet) usable; retrying later may succeed.
      code = ErrorCode::kUnavailable;
      break;
    case DDS_RETCODE_NOT_FOUND:
      // A file or peer the user's configuration names (Cyclone XML includes).
      code = user ? ErrorCode::kNotFound : ErrorCode::kInternal;
      break;
    case DDS_RETCODE_PRECONDITION_NOT_MET:
    case DDS_RETCODE_ALREADY_DELETED:
    case DDS_RETCODE_ILLEGAL_OPERATION:
    default:
      // Using an entity in a way or state our code should not: a bug.
      code = ErrorCode::kInternal;
      break;
  }
  std::string message(context);
  message += ": ";
  message += detail.empty() ? std::string_view(dds_strretcode(rc)) : detail;
  return make_error(code, std::move(message));
}

}  // namespace mvpd::transport::detail
