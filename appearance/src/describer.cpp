#include "mvpd/appearance/describer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "mvpd/base/median.hpp"

namespace mvpd::appearance {
namespace {

// Points nearer the camera than this (mm) are not sampled: behind it, MvP's projection (no
// check) would put them anywhere in the image.
constexpr double kMinDepthMm = 200;
// An occluder must be this much nearer (mm) than the point it hides: a bone crossing its own
// person's torso at the same depth hides nothing.
constexpr double kOcclusionMarginMm = 50;
// The limb radius (mm) the patch size is a fraction of.
constexpr double kLimbRadiusMm = 60;
// Where along a bone the samples sit (fractions from its first joint).
constexpr std::array<double, 3> kAlong = {0.3, 0.5, 0.7};
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

double depth(const calib::Camera& c, const double* X) {
  return c.R[2][0] * X[0] + c.R[2][1] * X[1] + c.R[2][2] * X[2] + c.t[2];
}

}  // namespace

Result<Describer> Describer::create(DescriberOptions options, std::vector<calib::Camera> cameras) {
  auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidInput, what); };
  if (options.num_joints <= 0) return bad("appearance: num_joints must be positive");
  if (options.bones.empty()) return bad("appearance: the descriptor needs at least one bone");
  for (std::size_t b = 0; b < options.bones.size(); ++b) {
    const auto [j0, j1] = options.bones[b];
    if (j0 < 0 || j1 < 0 || j0 >= options.num_joints || j1 >= options.num_joints || j0 == j1)
      return bad("appearance: bone " + std::to_string(b) + " (" + std::to_string(j0) + ", " +
                 std::to_string(j1) + ") must join two different joints in 0.." +
                 std::to_string(options.num_joints - 1));
  }
  if (cameras.empty()) return bad("appearance: no cameras");
  if (!(options.occluder_radius_mm >= 0) || !std::isfinite(options.occluder_radius_mm) ||
      !(options.same_person_mm >= 0) || !std::isfinite(options.same_person_mm) ||
      !(options.patch_fraction > 0) || !std::isfinite(options.patch_fraction) ||
      !std::isfinite(options.min_joint_confidence))
    return bad(
        "appearance: occluder_radius_mm and same_person_mm must be >= 0, patch_fraction > 0, "
        "all finite");
  return Describer(std::move(options), std::move(cameras));
}

Describer::Describer(DescriberOptions options, std::vector<calib::Camera> cameras)
    : options_(std::move(options)), cameras_(std::move(cameras)) {}

void Describer::describe(const std::vector<cv::Mat>& views, const float* joints_mm,
                         const float* joint_confidence, std::size_t persons,
                         std::vector<float>& out) const {
  const int nj = options_.num_joints;
  const int nb = static_cast<int>(options_.bones.size());
  const int dims = 3 * nb;
  const std::size_t np = persons;
  out.assign(np * dims, kNaN);
  if (np == 0 || joints_mm == nullptr) return;

  auto usable = [&](std::size_t p, int j) {
    const float* x = joints_mm + (p * nj + j) * 3;
    const float c = joint_confidence ? joint_confidence[p * nj + j] : 1.0f;
    return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]) && std::isfinite(c) &&
           c >= options_.min_joint_confidence;
  };
  auto joint = [&](std::size_t p, int j) { return joints_mm + (p * nj + j) * 3; };

  // Which detections are the same person (the network's duplicates do not hide each other).
  std::vector<char>& same = same_;
  same.assign(np * np, 0);
  for (std::size_t p = 0; p < np; ++p) {
    for (std::size_t q = p + 1; q < np; ++q) {
      double sum = 0;
      int n = 0;
      for (int j = 0; j < nj; ++j) {
        if (!usable(p, j) || !usable(q, j)) continue;
        const float *a = joint(p, j), *b = joint(q, j);
        sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                         (a[2] - b[2]) * (a[2] - b[2]));
        ++n;
      }
      same[p * np + q] = same[q * np + p] = n > 0 && sum / n < options_.same_person_mm;
    }
  }

  // Per person and bone, its colour in each view that saw it.
  const std::size_t nv = std::min(views.size(), cameras_.size());
  std::vector<float>& seen = seen_;
  std::vector<int>& seen_n = seen_n_;
  std::vector<Segment>& segments = segments_;
  std::vector<double>& world = world_;
  std::vector<double>& pixels = pixels_;
  seen.resize(np * nb * nv * 3);
  seen_n.assign(np * nb, 0);
  segments.resize(np * nb);
  std::vector<Box>& boxes = boxes_;
  boxes.resize(np);
  world.resize(static_cast<std::size_t>(nj) * 3);
  pixels.resize(static_cast<std::size_t>(nj) * 2);
  for (std::size_t v = 0; v < nv; ++v) {
    const cv::Mat& img = views[v];
    const calib::Camera& cam = cameras_[v];
    if (img.empty() || img.type() != CV_8UC3) continue;
    if (cam.width > 0 && cam.height > 0 && (img.cols != cam.width || img.rows != cam.height))
      continue;
    // Every person's bones in this view, as occluders.
    for (std::size_t p = 0; p < np; ++p) {
      for (int j = 0; j < nj; ++j)
        for (int k = 0; k < 3; ++k) world[j * 3 + k] = joint(p, j)[k];
      calib::project_points(cam, world.data(), static_cast<std::size_t>(nj), pixels.data());
      for (int b = 0; b < nb; ++b) {
        Segment& s = segments[p * nb + b];
        const auto [j0, j1] = options_.bones[b];
        s.valid = false;
        if (!usable(p, j0) || !usable(p, j1)) continue;
        s.z0 = depth(cam, &world[j0 * 3]);
        s.z1 = depth(cam, &world[j1 * 3]);
        if (s.z0 < kMinDepthMm || s.z1 < kMinDepthMm) continue;
        s.u0 = pixels[j0 * 2];
        s.v0 = pixels[j0 * 2 + 1];
        s.u1 = pixels[j1 * 2];
        s.v1 = pixels[j1 * 2 + 1];
        s.valid = std::isfinite(s.u0) && std::isfinite(s.v0) && std::isfinite(s.u1) &&
                  std::isfinite(s.v1);
      }
      // The person's footprint in this view: its bones' box, widened by the largest capsule
      // radius, and its nearest depth. Most samples lie outside most persons' boxes.
      Box& box = boxes[p];
      box = Box{};
      for (int b = 0; b < nb; ++b) {
        const Segment& s = segments[p * nb + b];
        if (!s.valid) continue;
        const double r = options_.occluder_radius_mm * cam.fx() / std::min(s.z0, s.z1);
        box.u0 = std::min({box.u0, s.u0 - r, s.u1 - r});
        box.u1 = std::max({box.u1, s.u0 + r, s.u1 + r});
        box.v0 = std::min({box.v0, s.v0 - r, s.v1 - r});
        box.v1 = std::max({box.v1, s.v0 + r, s.v1 + r});
        box.z = std::min({box.z, s.z0, s.z1});
      }
    }
    auto hidden = [&](std::size_t p, double u, double w, double z) {
      for (std::size_t q = 0; q < np; ++q) {
        if (q == p || same[p * np + q]) continue;
        const Box& box = boxes[q];
        if (box.z >= z - kOcclusionMarginMm || u < box.u0 || u > box.u1 || w < box.v0 || w > box.v1)
          continue;
        for (int b = 0; b < nb; ++b) {
          const Segment& s = segments[q * nb + b];
          if (!s.valid) continue;
          const double du = s.u1 - s.u0, dv = s.v1 - s.v0;
          const double len2 = du * du + dv * dv;
          double t = len2 > 0 ? ((u - s.u0) * du + (w - s.v0) * dv) / len2 : 0;
          t = std::clamp(t, 0.0, 1.0);
          const double zq = s.z0 + t * (s.z1 - s.z0);
          if (zq >= z - kOcclusionMarginMm) continue;
          const double eu = s.u0 + t * du - u, ev = s.v0 + t * dv - w;
          const double r = options_.occluder_radius_mm * cam.fx() / zq;
          if (eu * eu + ev * ev < r * r) return true;
        }
      }
      return false;
    };
    for (std::size_t p = 0; p < np; ++p) {
      for (int b = 0; b < nb; ++b) {
        const auto [j0, j1] = options_.bones[b];
        if (!usable(p, j0) || !usable(p, j1)) continue;
        std::array<std::array<float, 3>, kAlong.size()> colour{};
        int n = 0;
        for (double a : kAlong) {
          double X[3], uv[2];
          for (int k = 0; k < 3; ++k)
            X[k] = joint(p, j0)[k] + a * (joint(p, j1)[k] - joint(p, j0)[k]);
          const double z = depth(cam, X);
          if (z < kMinDepthMm) continue;
          calib::project_points(cam, X, 1, uv);
          if (!std::isfinite(uv[0]) || !std::isfinite(uv[1])) continue;
          const int cu = static_cast<int>(std::lround(uv[0]));
          const int cv_ = static_cast<int>(std::lround(uv[1]));
          if (cu < 0 || cv_ < 0 || cu >= img.cols || cv_ >= img.rows) continue;
          if (hidden(p, uv[0], uv[1], z)) continue;
          const int r = std::max(1, static_cast<int>(std::lround(options_.patch_fraction *
                                                                 kLimbRadiusMm * cam.fx() / z)));
          double sum[3] = {0, 0, 0};
          int count = 0;
          for (int y = std::max(0, cv_ - r); y <= std::min(img.rows - 1, cv_ + r); ++y) {
            const std::uint8_t* row = img.ptr<std::uint8_t>(y);
            for (int x = std::max(0, cu - r); x <= std::min(img.cols - 1, cu + r); ++x) {
              for (int k = 0; k < 3; ++k) sum[k] += row[3 * x + k];
              ++count;
            }
          }
          for (int k = 0; k < 3; ++k) colour[n][k] = static_cast<float>(sum[k] / (255.0 * count));
          ++n;
        }
        if (n == 0) continue;
        const std::size_t pb = p * nb + b;
        float* dst = &seen[(pb * nv + seen_n[pb]) * 3];
        for (int k = 0; k < 3; ++k) {
          float c[kAlong.size()];
          for (int i = 0; i < n; ++i) c[i] = colour[i][k];
          dst[k] = median_in_place(c, c + n);
        }
        seen_n[pb]++;
      }
    }
  }
  // Per bone: the median over the views that saw it.
  std::vector<float>& channel = channel_;
  channel.resize(nv);
  for (std::size_t pb = 0; pb < np * nb; ++pb) {
    const int n = seen_n[pb];
    if (n == 0) continue;
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < n; ++i) channel[i] = seen[(pb * nv + i) * 3 + k];
      out[pb * 3 + k] = median_in_place(channel.data(), channel.data() + n);
    }
  }
}

}  // namespace mvpd::appearance
