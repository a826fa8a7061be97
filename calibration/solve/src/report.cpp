#include "mvpd/calibration/solve/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mvpd::calib {
namespace {

double round_to(double v, double step) {
  return std::round(v / step) * step;
}

}  // namespace

std::string report_json(const SolveResult& result, const CharucoBoardSpec& board,
                        const std::string& recording) {
  const SolveReport& r = result.report;
  nlohmann::ordered_json j;
  j["format"] = "mvpd-calibration-report";
  j["version"] = 1;
  j["recording"] = recording;
  j["board"] = {{"squares_x", board.squares_x},
                {"squares_y", board.squares_y},
                {"square_mm", board.square_mm},
                {"marker_mm", board.marker_mm},
                {"dictionary", board.dictionary}};
  j["intrinsics"] = r.intrinsics;
  j["world"] = {{"frame", r.world_frame}, {"description", r.world}};
  j["rms_px"] = round_to(r.rms_px, 1e-4);
  j["initial_rms_px"] = round_to(r.initial_rms_px, 1e-4);
  j["iterations"] = r.iterations;
  j["board_poses"] = r.board_poses;
  nlohmann::ordered_json cams = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < r.cameras.size(); ++i) {
    const CameraReport& c = r.cameras[i];
    const Camera& s = result.cameras[i];
    const Vec3 centre = s.center();
    cams.push_back({{"name", c.name},
                    {"width", c.width},
                    {"height", c.height},
                    {"frames", c.frames},
                    {"frames_with_board", c.frames_with_board},
                    {"frames_skipped", c.frames_skipped},
                    {"frames_used", c.frames_used},
                    {"corners_used", c.corners_used},
                    {"outliers", c.outliers},
                    {"rejected_at_detection", c.rejected_at_detection},
                    {"rms_px", round_to(c.rms_px, 1e-4)},
                    {"max_px", round_to(c.max_px, 1e-4)},
                    {"K", s.K},
                    {"dist", s.dist},
                    {"R", s.R},
                    {"t", s.t},
                    {"centre_mm", centre},
                    {"coverage", c.name + ".coverage.png"}});
    auto& cam = cams.back();
    cam["excluded"] = c.excluded;
    cam["intrinsics_fit"] = {{"rms_px", round_to(c.intrinsics_rms_px, 1e-4)},
                             {"views", c.intrinsics_views},
                             {"resolved", c.resolved},
                             {"reason", c.resolve_reason}};
    cam["precision"] = {{"centre_sd_mm", round_to(c.sigma_centre_mm, 1e-4)},
                        {"rotation_sd_deg", round_to(c.sigma_rotation_deg, 1e-5)},
                        {"relative_to", r.cameras[static_cast<std::size_t>(r.root)].name}};
    nlohmann::ordered_json links = nlohmann::ordered_json::array();
    for (std::size_t o = 0; o < r.cameras.size(); ++o)
      if (o != i && !r.shared_frames.empty() && r.shared_frames[i][o] > 0)
        links.push_back({{"camera", r.cameras[o].name}, {"shared_frames", r.shared_frames[i][o]}});
    cam["links"] = links;
    nlohmann::ordered_json parent = nullptr;
    for (const auto& [p, ch] : r.tree)
      if (static_cast<std::size_t>(ch) == i) parent = r.cameras[static_cast<std::size_t>(p)].name;
    cam["tree_parent"] = parent;
  }
  j["cameras"] = cams;
  nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
  for (std::size_t a = 0; a < r.shared_frames.size(); ++a)
    for (std::size_t b = a + 1; b < r.shared_frames.size(); ++b)
      pairs.push_back({{"cameras", {r.cameras[a].name, r.cameras[b].name}},
                       {"shared_frames", r.shared_frames[a][b]}});
  j["pairs"] = pairs;
  nlohmann::ordered_json tree = nlohmann::ordered_json::array();
  for (const auto& [p, c] : r.tree)
    tree.push_back({{"parent", r.cameras[static_cast<std::size_t>(p)].name},
                    {"child", r.cameras[static_cast<std::size_t>(c)].name},
                    {"shared_frames", r.shared_frames[p][c]}});
  j["tree"] = {{"root", r.cameras[static_cast<std::size_t>(r.root)].name}, {"edges", tree}};
  nlohmann::ordered_json outliers = nlohmann::ordered_json::array();
  for (const Outlier& o : r.outliers)
    outliers.push_back({{"camera", r.cameras[static_cast<std::size_t>(o.camera)].name},
                        {"frame", o.frame},
                        {"corner", o.corner},
                        {"error_px", round_to(o.error_px, 1e-3)}});
  j["outliers"] = outliers;
  j["min_shared"] = r.min_shared;
  nlohmann::ordered_json weak = nlohmann::ordered_json::array();
  for (const WeakLink& w : r.weak_links)
    weak.push_back({{"cameras",
                     {r.cameras[static_cast<std::size_t>(w.child)].name,
                      r.cameras[static_cast<std::size_t>(w.parent)].name}},
                    {"shared_frames", w.shared},
                    {"sentence", w.sentence}});
  j["weak_links"] = weak;
  nlohmann::ordered_json excluded = nlohmann::ordered_json::array();
  for (const Exclusion& e : r.excluded)
    excluded.push_back(
        {{"camera", r.cameras[static_cast<std::size_t>(e.camera)].name}, {"reason", e.reason}});
  j["excluded"] = excluded;
  return j.dump(2) + "\n";
}

std::string report_summary(const SolveResult& result) {
  const SolveReport& r = result.report;
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-12s %7s %7s %7s %7s %8s %8s %8s %9s %8s %8s\n", "camera",
                "frames", "board", "skipped", "used", "corners", "outliers", "rms px", "fx",
                "sd mm", "sd deg");
  s << line;
  for (std::size_t i = 0; i < r.cameras.size(); ++i) {
    const CameraReport& c = r.cameras[i];
    if (c.excluded) {
      std::snprintf(line, sizeof line, "%-12s %7lld %7d %7d   excluded (below)\n", c.name.c_str(),
                    static_cast<long long>(c.frames), c.frames_with_board, c.frames_skipped);
      s << line;
      continue;
    }
    std::snprintf(line, sizeof line, "%-12s %7lld %7d %7d %7d %8d %8d %8.3f %9.2f %8.3f %8.4f\n",
                  c.name.c_str(), static_cast<long long>(c.frames), c.frames_with_board,
                  c.frames_skipped, c.frames_used, c.corners_used, c.outliers, c.rms_px,
                  result.cameras[i].fx(), c.sigma_centre_mm, c.sigma_rotation_deg);
    s << line;
  }
  s << "(sd: the expected precision of the camera's centre and rotation from the adjustment, "
       "relative to "
    << r.cameras[static_cast<std::size_t>(r.root)].name << ")\n";
  std::snprintf(
      line, sizeof line,
      "all: rms %.3f px (initial %.3f px), %d board poses, %d iterations, intrinsics %s\n",
      r.rms_px, r.initial_rms_px, r.board_poses, r.iterations, r.intrinsics.c_str());
  s << line;
  s << "frames seen by both cameras of each pair:\n";
  std::snprintf(line, sizeof line, "%-12s", "");
  s << line;
  for (const auto& c : r.cameras) {
    std::snprintf(line, sizeof line, " %8.8s", c.name.c_str());
    s << line;
  }
  s << "\n";
  for (std::size_t a = 0; a < r.cameras.size(); ++a) {
    std::snprintf(line, sizeof line, "%-12s", r.cameras[a].name.c_str());
    s << line;
    for (std::size_t b = 0; b < r.cameras.size(); ++b) {
      if (a == b)
        std::snprintf(line, sizeof line, " %8s", "-");
      else
        std::snprintf(line, sizeof line, " %8d", r.shared_frames[a][b]);
      s << line;
    }
    s << "\n";
  }
  s << "spanning tree from " << r.cameras[static_cast<std::size_t>(r.root)].name << ":";
  for (const auto& [p, c] : r.tree)
    s << " " << r.cameras[static_cast<std::size_t>(p)].name << "-"
      << r.cameras[static_cast<std::size_t>(c)].name << " (" << r.shared_frames[p][c] << ")";
  s << "\n";
  for (const WeakLink& w : r.weak_links) s << "weak link: " << w.sentence << "\n";
  for (const CameraReport& c : r.cameras)
    if (c.resolved && !c.excluded)
      s << "intrinsics solved again: " << c.resolve_reason
        << " (views and corners that did not agree dropped; now plausible)\n";
  for (const Exclusion& e : r.excluded) s << "excluded: " << e.reason << "\n";
  s << "world: " << r.world << "\n";
  if (!r.outliers.empty()) {
    s << r.outliers.size() << " outlier observations dropped";
    const std::size_t show = std::min<std::size_t>(5, r.outliers.size());
    s << " (largest first):";
    std::vector<Outlier> o = r.outliers;
    std::sort(o.begin(), o.end(),
              [](const Outlier& a, const Outlier& b) { return a.error_px > b.error_px; });
    for (std::size_t k = 0; k < show; ++k) {
      std::snprintf(line, sizeof line, " %s frame %lld corner %d %.1f px;",
                    r.cameras[static_cast<std::size_t>(o[k].camera)].name.c_str(),
                    static_cast<long long>(o[k].frame), o[k].corner, o[k].error_px);
      s << line;
    }
    s << "\n";
  }
  return s.str();
}

Result<std::vector<std::uint8_t>> coverage_png(const CameraReport& camera) {
  if (camera.width <= 0 || camera.height <= 0)
    return make_error(ErrorCode::kInternal, "coverage image of a camera without image size");
  const double scale = std::min(1.0, 640.0 / camera.width);
  const int w = std::max(1, static_cast<int>(std::lround(camera.width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(camera.height * scale)));
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(25, 25, 25));
  // Cells shaded by how many corners fell in them: empty cells are where the calibration knows
  // least about the lens.
  const int gx = 8, gy = 6;
  std::vector<int> count(gx * gy, 0);
  for (const auto& c : camera.corners) {
    const int cx = std::clamp(static_cast<int>(c[0] / camera.width * gx), 0, gx - 1);
    const int cy = std::clamp(static_cast<int>(c[1] / camera.height * gy), 0, gy - 1);
    ++count[cy * gx + cx];
  }
  const int most = std::max(1, *std::max_element(count.begin(), count.end()));
  for (int y = 0; y < gy; ++y)
    for (int x = 0; x < gx; ++x) {
      const int v = 25 + 70 * count[y * gx + x] / most;
      cv::rectangle(img, cv::Point(x * w / gx, y * h / gy),
                    cv::Point((x + 1) * w / gx - 1, (y + 1) * h / gy - 1), cv::Scalar(v, v, v),
                    cv::FILLED);
    }
  for (const auto& c : camera.corners) {
    const double e = std::min(1.0, c[2]);
    const cv::Scalar colour(40, 255 * (1 - e), 255 * e);  // BGR: green to red
    cv::circle(img, cv::Point(static_cast<int>(c[0] * scale), static_cast<int>(c[1] * scale)), 1,
               colour, cv::FILLED);
  }
  char label[256];
  std::snprintf(label, sizeof label, "%s: %d corners, %d frames, rms %.3f px", camera.name.c_str(),
                camera.corners_used, camera.frames_used, camera.rms_px);
  cv::putText(img, label, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png))
    return make_error(ErrorCode::kInternal, "PNG encoding of a coverage image failed");
  return png;
}

}  // namespace mvpd::calib
