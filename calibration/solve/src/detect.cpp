#include "mvpd/calibration/solve/detect.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace mvpd::calib {

struct CharucoDetector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::CharucoBoard> board;
  cv::Ptr<cv::aruco::DetectorParameters> parameters;
  float offset = 0;  // subtracted from interpolateCornersCharuco's coordinates
};

namespace {

// interpolateCornersCharuco (OpenCV 4.6) reports corners with the origin at the top-left corner
// of the first pixel (it shifts by half a pixel around its cornerSubPix call), while
// cv::cornerSubPix, calibrateCamera and mvpd's camera model put it at that pixel's centre. The
// shift is measured once, on a drawn board whose corners are known, so that a version that
// changes it does not bias every calibration by half a pixel.
float pixel_convention_offset(const CharucoDetector::Impl& impl, const CharucoBoardSpec& spec) {
  const int square_px = 40, margin = 20;
  cv::Mat board;
  impl.board->draw(cv::Size(spec.squares_x * square_px, spec.squares_y * square_px), board, 0, 1);
  cv::Mat image(board.rows + 2 * margin, board.cols + 2 * margin, CV_8UC1, cv::Scalar(255));
  board.copyTo(image(cv::Rect(margin, margin, board.cols, board.rows)));
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(image, impl.dictionary, marker_corners, marker_ids, impl.parameters);
  if (marker_ids.size() < 2) return 0.5f;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, image, impl.board, corners, ids);
  if (ids.empty()) return 0.5f;
  double sum = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const int per_row = spec.squares_x - 1;
    // The corner between pixels margin + k*square_px - 1 and margin + k*square_px: at
    // margin + k*square_px - 0.5 with the origin at a pixel centre.
    const double x = margin + (ids[i] % per_row + 1) * square_px - 0.5;
    const double y = margin + (ids[i] / per_row + 1) * square_px - 0.5;
    sum += (corners[i].x - x) + (corners[i].y - y);
  }
  const double mean = sum / (2.0 * static_cast<double>(ids.size()));
  return static_cast<float>(std::round(mean * 2) / 2);  // 0 or 0.5: a convention, not noise
}

}  // namespace

CharucoDetector::CharucoDetector(const CharucoBoardSpec& board) : board_(board) {
  auto impl = std::make_shared<Impl>();
  const ArucoDictionaryInfo* d = find_aruco_dictionary(board.dictionary);
  impl->dictionary = cv::aruco::getPredefinedDictionary(d ? d->opencv_id : 0);
  impl->board = cv::aruco::CharucoBoard::create(
      board.squares_x, board.squares_y, static_cast<float>(board.square_mm),
      static_cast<float>(board.marker_mm), impl->dictionary);
  impl->parameters = cv::aruco::DetectorParameters::create();
  // Markers only locate the board; the chessboard corners are what calibration uses, and
  // interpolateCornersCharuco refines those (cornerSubPix) itself.
  impl->parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  // Small and oblique markers (an 80 mm board 4-6 m away at 1280x720: 12-16 px squares, turned
  // up to 60 degrees): more threshold windows, smaller contours, finer bit sampling. Measured on
  // the synthetic renderer (docs/calibration.md): at 5 m the defaults find 5 of 24 corners face
  // on and none at 30 degrees, these all 24 up to 40 degrees.
  impl->parameters->adaptiveThreshWinSizeStep = 4;
  impl->parameters->minMarkerPerimeterRate = 0.01;
  impl->parameters->polygonalApproxAccuracyRate = 0.05;
  impl->parameters->perspectiveRemovePixelPerCell = 8;
  impl->parameters->perspectiveRemoveIgnoredMarginPerCell = 0.25;
  impl->parameters->minCornerDistanceRate = 0.02;
  impl->offset = pixel_convention_offset(*impl, board);
  impl_ = impl;
}

BoardView CharucoDetector::detect(const std::uint8_t* pixels, int width, int height,
                                  std::size_t stride, int channels) const {
  BoardView view;
  cv::Mat image(height, width, channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(pixels),
                stride);
  if (channels == 3) {
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    image = gray;
  }
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(image, impl_->dictionary, marker_corners, marker_ids, impl_->parameters,
                           rejected);
  // Markers the board does not have (another board, a false detection) are of no use.
  const int markers = board_.markers();
  std::vector<std::vector<cv::Point2f>> kept;
  std::vector<int> kept_ids;
  for (std::size_t i = 0; i < marker_ids.size(); ++i) {
    if (marker_ids[i] >= 0 && marker_ids[i] < markers) {
      kept.push_back(marker_corners[i]);
      kept_ids.push_back(marker_ids[i]);
    }
  }
  // Markers the first pass missed, found among the rejected candidates where the board's layout
  // puts them.
  if (kept_ids.size() >= 2 && !rejected.empty())
    cv::aruco::refineDetectedMarkers(image, impl_->board, kept, kept_ids, rejected);
  view.markers = static_cast<int>(kept_ids.size());
  if (kept_ids.size() < 2) return view;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(kept, kept_ids, image, impl_->board, corners, ids);
  // interpolateCornersCharuco's own refinement shrinks its window to 3x3 pixels on small squares
  // (its size is the distance to the nearest marker corner less 2 px), where cornerSubPix barely
  // moves the corner; it then adds the half pixel of its convention all the same, so small views
  // came out up to half a pixel off toward the bottom right (measured against the renderer's
  // truth: 0.65 px rms with squares of 15-20 px, mean offset -0.24/-0.30 px after the shift).
  // Each corner is therefore refined again here (cornerSubPix works in pixel-centre
  // coordinates), with a window as large as the white margin between the chessboard corner and
  // the markers allows (no marker edge inside it from 16 px squares on; at least 5x5 pixels),
  // started from interpolateCornersCharuco's output as it is: 0.23 px rms against the truth on
  // 15-20 px squares, 0.25 when started half a pixel up-left (where its shift says the corner is).
  std::vector<cv::Point2f> board_points;
  for (int id : ids) {
    double x, y;
    board_.corner_position(id, x, y);
    board_points.emplace_back(static_cast<float>(x), static_cast<float>(y));
  }
  if (ids.size() >= 4) {
    const cv::Mat H = cv::findHomography(board_points, corners, 0);
    const double margin = 0.5 * (board_.square_mm - board_.marker_mm) / board_.square_mm;
    const float s = static_cast<float>(board_.square_mm);
    std::vector<int> refined_ids;
    std::vector<cv::Point2f> refined, refined_board;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      double square_px = 0;
      if (!H.empty()) {
        std::vector<cv::Point2f> q = {board_points[i], board_points[i] + cv::Point2f(s, 0),
                                      board_points[i] + cv::Point2f(0, s)},
                                 r;
        cv::perspectiveTransform(q, r, H);
        square_px = std::min(cv::norm(r[1] - r[0]), cv::norm(r[2] - r[0]));
      }
      if (!(square_px > 0)) {  // no homography: keep OpenCV's corner
        refined.push_back(corners[i] - cv::Point2f(impl_->offset, impl_->offset));
        refined_ids.push_back(ids[i]);
        refined_board.push_back(board_points[i]);
        continue;
      }
      const int win = std::clamp(static_cast<int>(std::lround(margin * square_px)), 2, 10);
      std::vector<cv::Point2f> one = {corners[i]};
      cv::cornerSubPix(
          image, one, cv::Size(win, win), cv::Size(-1, -1),
          cv::TermCriteria(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS, 100, 0.001));
      // A corner that wanders a quarter square away is not a clean chessboard corner.
      if (!(cv::norm(one[0] - corners[i]) < 0.25 * square_px)) {
        ++view.rejected_corners;
        continue;
      }
      refined.push_back(one[0]);
      refined_ids.push_back(ids[i]);
      refined_board.push_back(board_points[i]);
    }
    corners.swap(refined);
    ids.swap(refined_ids);
    board_points.swap(refined_board);
  }
  if (ids.size() < 4) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      view.ids.push_back(ids[i]);
      view.pixels.push_back({corners[i].x - impl_->offset, corners[i].y - impl_->offset});
    }
    return view;
  }
  // Consistency: the board is a plane, so its corners follow one homography up to the lens
  // distortion. A threshold of 4 % of the view's extent tolerates strong distortion and still
  // catches a corner placed from a wrong marker (at least a square away).
  const cv::Rect box = cv::boundingRect(corners);
  const double threshold = std::max(3.0, 0.04 * std::max(box.width, box.height));
  std::vector<unsigned char> inliers;
  cv::Mat H =
      cv::findHomography(board_points, corners, cv::RANSAC, threshold, inliers, 2000, 0.999);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (!H.empty() && !inliers[i]) {
      ++view.rejected_corners;
      continue;
    }
    view.ids.push_back(ids[i]);
    view.pixels.push_back({corners[i].x, corners[i].y});
  }
  return view;
}

}  // namespace mvpd::calib
