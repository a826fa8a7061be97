// The one place where OpenCV's exceptions become mvpd errors (calibration_solve's classifier):
// the code decides what callers do, the message keeps OpenCV's own words for the log.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "mvpd/base/result.hpp"

namespace mvpd::calib {

// kResourceExhausted for allocation failures, kInvalidInput for arguments OpenCV refused (sizes,
// ranges, degenerate input such as views that do not determine a camera), kInternal otherwise.
// `context` is the sentence's start ("camera 'cam0': its board views do not determine its
// intrinsics").
inline Error cv_error(const cv::Exception& e, const std::string& context) {
  ErrorCode code = ErrorCode::kInternal;
  switch (e.code) {
    case cv::Error::StsNoMem:
      code = ErrorCode::kResourceExhausted;
      break;
    case cv::Error::StsBadArg:
    case cv::Error::StsBadSize:
    case cv::Error::StsOutOfRange:
    case cv::Error::StsUnmatchedSizes:
    case cv::Error::StsVecLengthErr:
    case cv::Error::StsBadFlag:
    case cv::Error::BadImageSize:
    case cv::Error::StsNoConv:
    case cv::Error::StsDivByZero:
      code = ErrorCode::kInvalidInput;
      break;
    default:
      break;
  }
  return make_error(code, context + " (OpenCV: " + e.err + ")");
}

}  // namespace mvpd::calib
