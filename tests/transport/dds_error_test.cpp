// classify_dds, transport's one switch from Cyclone DDS return codes to mvpd error codes.
#include "dds_error.hpp"

#include <gtest/gtest.h>

#include "mvpd/base/exit_code.hpp"

namespace {

using mvpd::ErrorCode;
using mvpd::transport::detail::classify_dds;
using mvpd::transport::detail::DdsInput;

// Catches a DDS timeout or resource shortage being reported as bad input (exit 2, "fix your
// config") or as a bug: they are runtime conditions, exit 1, whatever the call's input was.
TEST(DdsError, TimeoutAndResourcesAreRuntimeFailures) {
  for (DdsInput input : {DdsInput::kProgram, DdsInput::kUserConfig, DdsInput::kNetwork}) {
    const auto timeout = classify_dds(DDS_RETCODE_TIMEOUT, "take", input);
    EXPECT_EQ(timeout.code, ErrorCode::kTimeout);
    EXPECT_EQ(mvpd::exit_status(timeout), mvpd::kExitFailure);
    EXPECT_EQ(classify_dds(DDS_RETCODE_OUT_OF_RESOURCES, "write", input).code,
              ErrorCode::kResourceExhausted);
  }
}

// Catches every parameter/policy error being blamed on the user (or never): only when the call's
// input came from the user's configuration is it kInvalidInput.
TEST(DdsError, ParameterErrorsBlameTheUserOnlyForTheirConfig) {
  for (auto rc :
       {DDS_RETCODE_BAD_PARAMETER, DDS_RETCODE_INCONSISTENT_POLICY, DDS_RETCODE_UNSUPPORTED}) {
    EXPECT_EQ(classify_dds(rc, "create writer", DdsInput::kUserConfig).code,
              ErrorCode::kInvalidInput)
        << rc;
    EXPECT_EQ(classify_dds(rc, "attach", DdsInput::kProgram).code, ErrorCode::kInternal) << rc;
  }
  EXPECT_EQ(classify_dds(DDS_RETCODE_ERROR, "domain", DdsInput::kUserConfig).code,
            ErrorCode::kInvalidInput);
  EXPECT_EQ(classify_dds(DDS_RETCODE_ERROR, "join", DdsInput::kNetwork).code,
            ErrorCode::kUnavailable);
  EXPECT_EQ(classify_dds(DDS_RETCODE_ALREADY_DELETED, "take").code, ErrorCode::kInternal);
  EXPECT_EQ(classify_dds(DDS_RETCODE_PRECONDITION_NOT_MET, "take").code, ErrorCode::kInternal);
}

// Catches a message that loses the context or Cyclone's reason.
TEST(DdsError, MessageNamesContextAndReason) {
  EXPECT_EQ(classify_dds(DDS_RETCODE_TIMEOUT, "DDS wait failed").message,
            std::string("DDS wait failed: ") + dds_strretcode(DDS_RETCODE_TIMEOUT));
  EXPECT_EQ(classify_dds(DDS_RETCODE_ERROR, "xml", DdsInput::kUserConfig, "parser error").message,
            "xml: parser error");
}

}  // namespace
