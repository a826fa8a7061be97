// A ChArUco calibration board: a chessboard of squares_x by squares_y squares whose white squares
// hold ArUco markers of one dictionary (OpenCV's layout: the top-left square is black). The board
// file (`mvpctl calib board -o board.yaml`) is a small YAML mapping:
//
//   type: charuco
//   squares_x: 7        # columns
//   squares_y: 5        # rows
//   square_mm: 80
//   marker_mm: 60
//   dictionary: DICT_5X5_100
//
// The board frame: origin at the board's top-left outer corner, x along the columns, y down the
// rows, z into the board (as OpenCV's CharucoBoard), millimetres. Inner chessboard corner k
// (row-major over (squares_x-1) x (squares_y-1)) is at ((k % (sx-1) + 1) * s, (k / (sx-1) + 1) *
// s).
//
// This header is OpenCV-free (capture, config and the light mvpctl read boards); the dictionary
// table below mirrors cv::aruco::PREDEFINED_DICTIONARY_NAME. All functions are pure and
// thread-safe; load_board blocks on reading its file.
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::calib {

struct ArucoDictionaryInfo {
  const char* name;  // "DICT_5X5_100"
  int opencv_id;     // cv::aruco::PREDEFINED_DICTIONARY_NAME value
  int markers;       // how many distinct markers the dictionary holds
  int bits;          // marker side in bits (without the border)
};

// Every predefined dictionary of OpenCV 4.6's aruco module.
const std::vector<ArucoDictionaryInfo>& aruco_dictionaries();
// nullptr for an unknown name.
const ArucoDictionaryInfo* find_aruco_dictionary(const std::string& name);

struct CharucoBoardSpec {
  int squares_x = 7;
  int squares_y = 5;
  double square_mm = 80;
  double marker_mm = 60;
  std::string dictionary = "DICT_5X5_100";

  int markers() const { return squares_x * squares_y / 2; }
  int corners() const { return (squares_x - 1) * (squares_y - 1); }
  double width_mm() const { return squares_x * square_mm; }
  double height_mm() const { return squares_y * square_mm; }
  // Board-frame position (mm, z = 0) of inner corner `id`.
  void corner_position(int id, double& x, double& y) const;
};

// What a board problem is about, for callers to route on (a flag, a file key) without reading
// the sentence.
enum class BoardField {
  kSquares,     // squares_x / squares_y
  kSquareMm,    // square_mm
  kMarkerMm,    // marker_mm (also: too large for its square)
  kDictionary,  // an unknown dictionary
  kMarkers,     // the dictionary has too few markers for the squares (squares and dictionary)
};
struct BoardProblem {
  BoardField field;
  std::string message;  // one sentence
};

// The board's problems (empty: valid): at least 3x3 squares and at most 100 per side, positive
// sizes, the marker smaller than its square (at most 95 %: a marker must leave a white rim for
// the chessboard corner), a known dictionary with enough markers for the board.
std::vector<BoardProblem> board_problems(const CharucoBoardSpec& board);

// Reads a board file. Errors: kNotFound (no such file), kInvalidInput with every problem as
// `file:line:column: message` (unknown keys, bad numbers, the checks of board_problems).
Result<CharucoBoardSpec> load_board(const std::string& path);

// The board file text (loads back to the same spec).
std::string board_yaml(const CharucoBoardSpec& board);

}  // namespace mvpd::calib
