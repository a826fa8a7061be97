// ChArUco corner detection in one image (OpenCV's aruco module): markers, then the chessboard
// corners between them interpolated and refined to sub-pixel precision by
// cv::aruco::interpolateCornersCharuco, then a consistency check that drops corners a
// mis-detected marker put in the wrong place (a RANSAC homography of the view, loose enough for
// lens distortion).
//
// A detector is cheap to copy (it shares the immutable board); detect() is const and may run on
// several threads at once on different detectors or the same one. It never blocks and never fails:
// an image without the board gives an empty view.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/camera.hpp"

namespace mvpd::calib {

struct BoardView {
  std::int64_t frame = -1;   // the recording's set index
  std::vector<int> ids;      // chessboard corner ids (board.hpp numbering)
  std::vector<Vec2> pixels;  // their image positions, pixel-centre coordinates
  int markers = 0;           // ArUco markers found
  int rejected_corners = 0;  // corners dropped by the consistency check
};

class CharucoDetector {
 public:
  // The board must be valid (board_problems empty).
  explicit CharucoDetector(const CharucoBoardSpec& board);

  // `pixels`: 8-bit rows of `width` pixels of `channels` (1: grey, 3: BGR) bytes, `stride` bytes
  // apart.
  BoardView detect(const std::uint8_t* pixels, int width, int height, std::size_t stride,
                   int channels = 1) const;

  const CharucoBoardSpec& board() const { return board_; }

  struct Impl;  // OpenCV's objects (detect.cpp)

 private:
  CharucoBoardSpec board_;
  std::shared_ptr<const Impl> impl_;
};

}  // namespace mvpd::calib
