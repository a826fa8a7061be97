// The printable board: a PNG at a stated resolution (its pHYs chunk carries the DPI, so image
// viewers and printers scale it to true size) and, where cairo is available, a PDF page of a
// standard paper size with the board at 100 % scale, its description and a 100 mm check bar.
// Pure apart from the returned bytes; thread-safe; never block.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/board.hpp"

namespace mvpd::calib {

// 8-bit grey PNG of the board (no margin beyond the squares: the paper is the margin) at `dpi`.
// Errors: kInvalidInput for a dpi outside 50..1200 or an image over 20000 pixels a side.
Result<std::vector<std::uint8_t>> board_png(const CharucoBoardSpec& board, double dpi);

// Paper sizes for board_pdf: A4, A3, A2, A1, A0, letter, tabloid (case-insensitive).
bool paper_size_mm(const std::string& paper, double& width_mm, double& height_mm);

// True when this build can write PDFs (cairo was found).
bool have_pdf();

// One PDF page of `paper` (portrait or landscape, whichever fits) with the board at true scale.
// Errors: kInvalidInput (unknown paper, board larger than the page less 5 mm margins and the
// caption), kUnavailable (built without cairo), kInternal (cairo failed).
Result<std::vector<std::uint8_t>> board_pdf(const CharucoBoardSpec& board,
                                            const std::string& paper);

}  // namespace mvpd::calib
