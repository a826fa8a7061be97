// What `mvpctl calib solve` tells the user about a calibration: the report as JSON (stable
// keys, documented in docs/calibration.md), a readable summary, and per-camera coverage images
// (where in the image corners were seen, coloured by their reprojection error). Pure functions;
// thread-safe; never block.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/solve/solve.hpp"

namespace mvpd::calib {

// The report JSON (`cameras` with their solved calibration and statistics, `pairs`, `tree`,
// `outliers`, `world`, overall rms).
std::string report_json(const SolveResult& result, const CharucoBoardSpec& board,
                        const std::string& recording);

// The summary printed on stdout: one table line per camera, the pair connectivity, outliers.
std::string report_summary(const SolveResult& result);

// A PNG (the camera's image at most 640 pixels wide): every inlier corner as a dot coloured from
// green (0 px) to red (>= 1 px error), on a dark image with a 8x6 grid whose cells are shaded by
// how many corners fell in them. Errors: kInternal when encoding fails.
Result<std::vector<std::uint8_t>> coverage_png(const CameraReport& camera);

}  // namespace mvpd::calib
