#include "mvpd/calibration/solve/board_image.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#ifdef MVPD_HAVE_CAIRO
#include <cairo-pdf.h>
#include <cairo.h>
#endif

namespace mvpd::calib {
namespace {

cv::Mat draw_board(const CharucoBoardSpec& board, double pixels_per_mm) {
  const ArucoDictionaryInfo* d = find_aruco_dictionary(board.dictionary);
  auto cv_board = cv::aruco::CharucoBoard::create(
      board.squares_x, board.squares_y, static_cast<float>(board.square_mm),
      static_cast<float>(board.marker_mm), cv::aruco::getPredefinedDictionary(d->opencv_id));
  cv::Mat img;
  cv_board->draw(cv::Size(static_cast<int>(std::lround(board.width_mm() * pixels_per_mm)),
                          static_cast<int>(std::lround(board.height_mm() * pixels_per_mm))),
                 img, 0, 1);
  return img;
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t n, std::uint32_t crc = 0xffffffffu) {
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc;
}

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

}  // namespace

Result<std::vector<std::uint8_t>> board_png(const CharucoBoardSpec& board, double dpi) {
  if (!(dpi >= 50 && dpi <= 1200))
    return make_error(ErrorCode::kInvalidInput, "--dpi must be 50 to 1200");
  const double ppmm = dpi / 25.4;
  if (std::max(board.width_mm(), board.height_mm()) * ppmm > 20000)
    return make_error(ErrorCode::kInvalidInput, "the board would be over 20000 pixels a side at " +
                                                    std::to_string(static_cast<int>(dpi)) +
                                                    " dpi: lower --dpi");
  const auto problems = board_problems(board);
  if (!problems.empty()) return make_error(ErrorCode::kInvalidInput, problems.front().message);
  const cv::Mat img = draw_board(board, ppmm);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png) || png.size() < 33)
    return make_error(ErrorCode::kInternal, "PNG encoding of the board failed");
  // Insert a pHYs chunk (pixels per metre) after IHDR (8 bytes signature + 25 bytes IHDR).
  std::vector<std::uint8_t> chunk;
  const auto ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
  put32(chunk, 9);
  const std::size_t type_at = chunk.size();
  for (char c : std::string("pHYs")) chunk.push_back(static_cast<std::uint8_t>(c));
  put32(chunk, ppm);
  put32(chunk, ppm);
  chunk.push_back(1);  // unit: metre
  put32(chunk, crc32(chunk.data() + type_at, chunk.size() - type_at) ^ 0xffffffffu);
  png.insert(png.begin() + 33, chunk.begin(), chunk.end());
  return png;
}

bool paper_size_mm(const std::string& paper, double& w, double& h) {
  std::string p = paper;
  std::transform(p.begin(), p.end(), p.begin(), [](unsigned char c) { return std::tolower(c); });
  struct Size {
    const char* name;
    double w, h;
  };
  static const Size sizes[] = {
      {"a4", 210, 297},  {"a3", 297, 420},         {"a2", 420, 594},         {"a1", 594, 841},
      {"a0", 841, 1189}, {"letter", 215.9, 279.4}, {"tabloid", 279.4, 431.8}};
  for (const Size& s : sizes)
    if (p == s.name) {
      w = s.w;
      h = s.h;
      return true;
    }
  return false;
}

bool have_pdf() {
#ifdef MVPD_HAVE_CAIRO
  return true;
#else
  return false;
#endif
}

#ifdef MVPD_HAVE_CAIRO
namespace {
cairo_status_t append(void* closure, const unsigned char* data, unsigned int length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(closure);
  out->insert(out->end(), data, data + length);
  return CAIRO_STATUS_SUCCESS;
}
}  // namespace
#endif

Result<std::vector<std::uint8_t>> board_pdf(const CharucoBoardSpec& board,
                                            const std::string& paper) {
  double pw, ph;
  if (!paper_size_mm(paper, pw, ph))
    return make_error(ErrorCode::kInvalidInput, "--paper: unknown paper '" + paper +
                                                    "' (A4, A3, A2, A1, A0, letter or tabloid)");
  const auto problems = board_problems(board);
  if (!problems.empty()) return make_error(ErrorCode::kInvalidInput, problems.front().message);
  // Board plus 5 mm margins (what printers leave blank) and 7 mm for the caption below it.
  const double need_w = board.width_mm() + 10, need_h = board.height_mm() + 17;
  bool landscape = false;
  if (need_w > pw || need_h > ph) {
    if (need_w <= ph && need_h <= pw) {
      landscape = true;
      std::swap(pw, ph);
    } else {
      return make_error(ErrorCode::kInvalidInput,
                        "the board (" + std::to_string(static_cast<int>(board.width_mm())) + "x" +
                            std::to_string(static_cast<int>(board.height_mm())) +
                            " mm) does not fit on " + paper + " (" +
                            std::to_string(static_cast<int>(pw)) + "x" +
                            std::to_string(static_cast<int>(ph)) +
                            " mm) with 5 mm margins: use a larger --paper (true scale matters: "
                            "the square size is the calibration's scale)");
    }
  }
  (void)landscape;
#ifndef MVPD_HAVE_CAIRO
  return make_error(ErrorCode::kUnavailable,
                    "this build has no PDF output (cairo); write --png and print it at its DPI");
#else
  const double pt = 72.0 / 25.4;  // PDF points per mm
  std::vector<std::uint8_t> out;
  // Owners of the cairo objects (destroyed in reverse order of creation).
  using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
  using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;
  using Pattern = std::unique_ptr<cairo_pattern_t, decltype(&cairo_pattern_destroy)>;
  Surface surface(cairo_pdf_surface_create_for_stream(append, &out, pw * pt, ph * pt),
                  cairo_surface_destroy);
  // The board as a bitmap at 10 px/mm (0.1 mm: far below printer registration), drawn without
  // smoothing so that edges stay sharp at any zoom.
  const double ppmm = 10.0;
  const cv::Mat img = draw_board(board, ppmm);
  Surface bitmap(cairo_image_surface_create(CAIRO_FORMAT_A8, img.cols, img.rows),
                 cairo_surface_destroy);
  cairo_surface_flush(bitmap.get());
  unsigned char* data = cairo_image_surface_get_data(bitmap.get());
  const int stride = cairo_image_surface_get_stride(bitmap.get());
  if (data == nullptr) return make_error(ErrorCode::kResourceExhausted, "no memory for the PDF");
  for (int y = 0; y < img.rows; ++y) {
    const std::uint8_t* row = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; ++x)
      data[y * stride + x] = static_cast<unsigned char>(255 - row[x]);  // alpha = ink
  }
  cairo_surface_mark_dirty(bitmap.get());
  {
    Context cr(cairo_create(surface.get()), cairo_destroy);
    const double x0 = (pw - board.width_mm()) / 2, y0 = 5;
    cairo_save(cr.get());
    cairo_scale(cr.get(), pt, pt);
    cairo_translate(cr.get(), x0, y0);
    cairo_scale(cr.get(), 1.0 / ppmm, 1.0 / ppmm);
    cairo_set_source_rgb(cr.get(), 0, 0, 0);
    {
      Pattern pattern(cairo_pattern_create_for_surface(bitmap.get()), cairo_pattern_destroy);
      cairo_pattern_set_filter(pattern.get(), CAIRO_FILTER_NEAREST);
      cairo_mask(cr.get(), pattern.get());
    }
    cairo_restore(cr.get());
    // Caption and a 100 mm bar to check the print scale with a ruler.
    cairo_set_source_rgb(cr.get(), 0, 0, 0);
    cairo_select_font_face(cr.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr.get(), 3 * pt);
    const double cy = y0 + board.height_mm() + 4;
    char caption[256];
    std::snprintf(caption, sizeof caption,
                  "ChArUco %dx%d, squares %g mm, markers %g mm, %s. Print at 100 %% (no "
                  "scaling); the bar is 100 mm.",
                  board.squares_x, board.squares_y, board.square_mm, board.marker_mm,
                  board.dictionary.c_str());
    cairo_move_to(cr.get(), x0 * pt, cy * pt);
    cairo_show_text(cr.get(), caption);
    cairo_rectangle(cr.get(), x0 * pt, (cy + 1.5) * pt, 100 * pt, 1 * pt);
    cairo_fill(cr.get());
    cairo_show_page(cr.get());
  }
  cairo_surface_finish(surface.get());
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS)
    return make_error(ErrorCode::kInternal,
                      std::string("PDF output failed: ") + cairo_status_to_string(status));
  return out;
#endif
}

}  // namespace mvpd::calib
