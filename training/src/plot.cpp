// Training curves as a PNG with OpenCV drawing: one panel per metric, epochs on x.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "input_limits.hpp"
#include "mvpd/base/input_file.hpp"
#include "mvpd/training/trainer.hpp"

namespace mvpd::training {
namespace {

void panel(cv::Mat& img, cv::Rect r, const std::string& title, const std::vector<double>& x,
           const std::vector<double>& y) {
  cv::rectangle(img, r, cv::Scalar(180, 180, 180), 1);
  cv::putText(img, title, {r.x + 8, r.y + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1,
              cv::LINE_AA);
  if (y.empty()) return;
  double lo = *std::min_element(y.begin(), y.end()), hi = *std::max_element(y.begin(), y.end());
  if (hi - lo < 1e-12) {
    hi += 0.5;
    lo -= 0.5;
  }
  const double x0 = x.front(), x1 = std::max(x.back(), x.front() + 1);
  const int L = r.x + 60, R = r.x + r.width - 10, T = r.y + 28, B = r.y + r.height - 24;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", hi);
  cv::putText(img, buf, {r.x + 4, T + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1,
              cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "%.4g", lo);
  cv::putText(img, buf, {r.x + 4, B}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "epoch %.0f .. %.0f", x0, x.back());
  cv::putText(img, buf, {L, B + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1, cv::LINE_AA);
  cv::line(img, {L, B}, {R, B}, {120, 120, 120});
  cv::line(img, {L, T}, {L, B}, {120, 120, 120});
  std::vector<cv::Point> pts;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const int px = L + static_cast<int>(std::lround((x[i] - x0) / (x1 - x0) * (R - L)));
    const int py = B - static_cast<int>(std::lround((y[i] - lo) / (hi - lo) * (B - T)));
    pts.push_back({px, py});
  }
  cv::polylines(img, pts, false, cv::Scalar(200, 80, 20), 2, cv::LINE_AA);
  for (const auto& p : pts) cv::circle(img, p, 2, cv::Scalar(200, 80, 20), -1, cv::LINE_AA);
}

}  // namespace

Status plot_metrics(const std::string& metrics_jsonl, const std::string& png_path) {
  MVPD_ASSIGN_OR_RETURN(const std::string metrics, read_input_file(metrics_jsonl, kTextStateInput));
  std::istringstream f(metrics);
  // The MvP stage logs the authors' loss terms; the backbone stage (2-D heatmap pretraining)
  // logs its heatmap loss. The first line's "stage" picks the panels.
  std::vector<std::string> keys = {
      "loss",       "loss_ce", "loss_pose_perjoint", "mpjpe_mm", "loss_pose_perprojection",
      "class_error"};
  std::vector<std::string> titles = {
      "total loss (all layers, weighted)",   "focal loss (final layer)",
      "3-D joint L1 (final layer, mm)",      "MPJPE matched (final layer, mm)",
      "2-D projection L1 (final layer, px)", "class error (%)"};
  std::vector<double> x;
  std::vector<std::vector<double>> ys;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    try {
      auto j = nlohmann::json::parse(line);
      if (x.empty() && j.value("stage", std::string("mvp")) == "backbone") {
        keys = {"loss_heatmap", "lr", "iterations_per_s"};
        titles = {"heatmap loss (JointsMSELoss)", "learning rate", "iterations / s"};
        // Runs logged before the 2-D peak errors existed plot without them.
        if (j.contains("heatmap_peak_error_px")) {
          keys.insert(keys.begin() + 1, {"heatmap_peak_error_px", "heatmap_peak_within_2sigma"});
          titles.insert(titles.begin() + 1,
                        {"2-D peak error (raw-image px)", "peaks within 2 sigma (fraction)"});
        }
        if (j.contains("heatmap_peak_median_input_px")) {
          keys.insert(keys.begin() + 3,
                      {"heatmap_peak_median_input_px", "heatmap_peak_swapped_fraction"});
          titles.insert(titles.begin() + 3, {"2-D peak error, median (model input px)",
                                             "peaks nearer the mirror joint (fraction)"});
        }
        if (j.contains("heatmap_triangulated_consensus_median_mm")) {
          keys.insert(keys.end() - 2, {"heatmap_triangulated_consensus_median_mm",
                                       "heatmap_triangulated_consensus_error_mm"});
          titles.insert(titles.end() - 2, {"peaks triangulated (consensus): median error (mm)",
                                           "peaks triangulated (consensus): mean error (mm)"});
        }
      }
      if (ys.empty()) ys.resize(keys.size());
      x.push_back(j.at("epoch").get<double>());
      for (std::size_t k = 0; k < keys.size(); ++k) ys[k].push_back(j.at(keys[k]).get<double>());
    } catch (const nlohmann::json::exception& e) {
      return make_error(ErrorCode::kInvalidInput,
                        metrics_jsonl + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  if (x.empty())
    return make_error(ErrorCode::kInvalidInput, metrics_jsonl + ": no epochs logged yet");
  const int rows = static_cast<int>((keys.size() + 1) / 2);
  cv::Mat img(rows * 240, 960, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t k = 0; k < keys.size(); ++k)
    panel(img,
          cv::Rect(static_cast<int>(k % 2) * 480 + 5, static_cast<int>(k / 2) * 240 + 5, 470, 230),
          titles[k], x, ys[k]);
  try {
    if (!cv::imwrite(png_path, img)) return make_error(ErrorCode::kIo, "cannot write " + png_path);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kIo, "cannot write " + png_path + ": " + e.what());
  }
  return {};
}

}  // namespace mvpd::training
