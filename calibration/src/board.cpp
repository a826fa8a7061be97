#include "mvpd/calibration/board.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/yaml/reader.hpp"

namespace mvpd::calib {

const std::vector<ArucoDictionaryInfo>& aruco_dictionaries() {
  // Values and sizes as in OpenCV 4.6's opencv2/aruco/dictionary.hpp.
  static const std::vector<ArucoDictionaryInfo> table = {
      {"DICT_4X4_50", 0, 50, 4},
      {"DICT_4X4_100", 1, 100, 4},
      {"DICT_4X4_250", 2, 250, 4},
      {"DICT_4X4_1000", 3, 1000, 4},
      {"DICT_5X5_50", 4, 50, 5},
      {"DICT_5X5_100", 5, 100, 5},
      {"DICT_5X5_250", 6, 250, 5},
      {"DICT_5X5_1000", 7, 1000, 5},
      {"DICT_6X6_50", 8, 50, 6},
      {"DICT_6X6_100", 9, 100, 6},
      {"DICT_6X6_250", 10, 250, 6},
      {"DICT_6X6_1000", 11, 1000, 6},
      {"DICT_7X7_50", 12, 50, 7},
      {"DICT_7X7_100", 13, 100, 7},
      {"DICT_7X7_250", 14, 250, 7},
      {"DICT_7X7_1000", 15, 1000, 7},
      {"DICT_ARUCO_ORIGINAL", 16, 1024, 6},
      {"DICT_APRILTAG_16h5", 17, 30, 4},
      {"DICT_APRILTAG_25h9", 18, 35, 5},
      {"DICT_APRILTAG_36h10", 19, 2320, 6},
      {"DICT_APRILTAG_36h11", 20, 587, 6},
  };
  return table;
}

const ArucoDictionaryInfo* find_aruco_dictionary(const std::string& name) {
  for (const auto& d : aruco_dictionaries())
    if (name == d.name) return &d;
  return nullptr;
}

void CharucoBoardSpec::corner_position(int id, double& x, double& y) const {
  const int per_row = squares_x - 1;
  x = (id % per_row + 1) * square_mm;
  y = (id / per_row + 1) * square_mm;
}

std::vector<BoardProblem> board_problems(const CharucoBoardSpec& b) {
  std::vector<BoardProblem> out;
  if (b.squares_x < 3 || b.squares_y < 3 || b.squares_x > 100 || b.squares_y > 100)
    out.push_back({BoardField::kSquares, "the board needs 3 to 100 squares per side, not " +
                                             std::to_string(b.squares_x) + "x" +
                                             std::to_string(b.squares_y)});
  if (!(b.square_mm > 0) || !std::isfinite(b.square_mm))
    out.push_back({BoardField::kSquareMm, "square_mm must be a positive length"});
  if (!(b.marker_mm > 0) || !std::isfinite(b.marker_mm))
    out.push_back({BoardField::kMarkerMm, "marker_mm must be a positive length"});
  if (b.square_mm > 0 && b.marker_mm > 0 && b.marker_mm > 0.95 * b.square_mm) {
    std::ostringstream s;
    s << "marker_mm (" << b.marker_mm << ") must be smaller than square_mm (" << b.square_mm
      << "): at most 95 % of it, so that a white rim separates the marker from the corners";
    out.push_back({BoardField::kMarkerMm, s.str()});
  }
  const ArucoDictionaryInfo* d = find_aruco_dictionary(b.dictionary);
  if (d == nullptr) {
    std::vector<std::string> names;
    for (const auto& x : aruco_dictionaries()) names.emplace_back(x.name);
    const std::string near = closest_match(b.dictionary, names);
    out.push_back(
        {BoardField::kDictionary, "unknown dictionary '" + b.dictionary + "'" +
                                      (near.empty() ? std::string(" (e.g. DICT_5X5_100)")
                                                    : " (did you mean '" + near + "'?)")});
  } else if (b.squares_x >= 3 && b.squares_y >= 3 && b.markers() > d->markers) {
    out.push_back({BoardField::kMarkers, "a " + std::to_string(b.squares_x) + "x" +
                                             std::to_string(b.squares_y) + " board needs " +
                                             std::to_string(b.markers()) + " markers but " +
                                             d->name + " has only " + std::to_string(d->markers)});
  }
  return out;
}

Result<CharucoBoardSpec> load_board(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return make_error(ErrorCode::kNotFound, path + ": no such board file");
  Diagnostics diagnostics;
  YamlReader reader(path, diagnostics);
  auto root = reader.load_file();
  if (!root) return diagnostics.to_error();
  CharucoBoardSpec b;
  if (!reader.expect_map(*root, "the board file")) return diagnostics.to_error();
  const YAML::Node& n = *root;
  reader.check_keys(n, {"type", "squares_x", "squares_y", "square_mm", "marker_mm", "dictionary"},
                    "board");
  for (const char* key : {"squares_x", "squares_y", "square_mm", "marker_mm", "dictionary"})
    if (!n[key]) reader.error(n, std::string("board is missing '") + key + "'");
  if (n["type"]) reader.choice(n["type"], "board.type", {"charuco"});
  bool numbers_ok = diagnostics.empty();
  if (n["squares_x"]) {
    if (auto v = reader.integer(n["squares_x"], "board.squares_x", 3, 100))
      b.squares_x = static_cast<int>(*v);
    else
      numbers_ok = false;
  }
  if (n["squares_y"]) {
    if (auto v = reader.integer(n["squares_y"], "board.squares_y", 3, 100))
      b.squares_y = static_cast<int>(*v);
    else
      numbers_ok = false;
  }
  if (n["square_mm"]) {
    if (auto v = reader.number(n["square_mm"], "board.square_mm", 1e-3, 1e5))
      b.square_mm = *v;
    else
      numbers_ok = false;
  }
  if (n["marker_mm"]) {
    if (auto v = reader.number(n["marker_mm"], "board.marker_mm", 1e-3, 1e5))
      b.marker_mm = *v;
    else
      numbers_ok = false;
  }
  if (n["dictionary"]) {
    if (auto v = reader.string(n["dictionary"], "board.dictionary")) b.dictionary = *v;
  }
  if (numbers_ok) {
    // The cross-field checks, each placed at the key it is about.
    for (const BoardProblem& p : board_problems(b)) {
      const char* key = "squares_x";
      switch (p.field) {
        case BoardField::kDictionary:
        case BoardField::kMarkers:
          key = "dictionary";
          break;
        case BoardField::kMarkerMm:
          key = "marker_mm";
          break;
        case BoardField::kSquareMm:
          key = "square_mm";
          break;
        case BoardField::kSquares:
          break;
      }
      reader.error(n[key] ? n[key] : n, "board: " + p.message);
    }
  }
  if (!diagnostics.empty()) return diagnostics.to_error();
  return b;
}

std::string board_yaml(const CharucoBoardSpec& b) {
  std::ostringstream s;
  s << "# ChArUco calibration board (mvpctl calib board); print at true scale.\n"
    << "type: charuco\n"
    << "squares_x: " << b.squares_x << "  # columns\n"
    << "squares_y: " << b.squares_y << "  # rows\n"
    << "square_mm: " << format_double(b.square_mm) << "\n"
    << "marker_mm: " << format_double(b.marker_mm) << "\n"
    << "dictionary: " << b.dictionary << "\n";
  return s.str();
}

}  // namespace mvpd::calib
