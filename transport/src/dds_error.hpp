// The one place where a Cyclone DDS return code becomes an mvpd::Error (one switch, as
// cyclonedds-cxx maps return codes to exception types). Every failing dds_* call in transport/
// goes through classify_dds(); callers decide by the ErrorCode (a timeout is kTimeout, exit 1;
// only what the user's configuration caused is kInvalidInput, exit 2), never by text.
//
// Transport-internal header (includes dds.h). Thread-safe; never blocks.
#pragma once

#include <dds/dds.h>

#include <string_view>

#include "mvpd/base/result.hpp"

namespace mvpd::transport::detail {

// What the failing call's variable inputs were; it decides only the codes that blame an input.
enum class DdsInput {
  kProgram,     // handles and arguments of our own: parameter/policy errors are bugs (kInternal)
  kUserConfig,  // QoS values or Cyclone XML from the user: those errors are kInvalidInput
  kNetwork,     // joining a domain (interfaces, ports, peers): a generic failure is kUnavailable
};

// `rc` is a negative dds_return_t (or a negative entity handle). Message: "context: detail",
// where detail defaults to dds_strretcode(rc).
Error classify_dds(dds_return_t rc, std::string_view context, DdsInput input = DdsInput::kProgram,
                   std::string_view detail = {});

}  // namespace mvpd::transport::detail
