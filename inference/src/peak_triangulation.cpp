#include "mvpd/inference/peak_triangulation.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

namespace mvpd::inference {
namespace {

// lib/utils/cameras.py's distortion, inverted by fixed-point iteration (as OpenCV's
// undistortPoints): distorted normalised (xd, yd) -> undistorted (x, y).
std::array<double, 2> undistort(const ViewCamera& c, double xd, double yd) {
  double x = xd, y = yd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1 + c.k[0] * r2 + c.k[1] * r2 * r2 + c.k[2] * r2 * r2 * r2;
    const double tan = c.p[0] * y + c.p[1] * x;
    const double corr = radial + 2 * tan;
    x = (xd - c.p[1] * r2) / corr;
    y = (yd - c.p[0] * r2) / corr;
  }
  return {x, y};
}

double reprojection(const std::array<double, 3>& P, const PeakRay& r,
                    const std::vector<ViewInput>& views, double heat_per_input) {
  const auto q = heat_projection(P, views[r.view], heat_per_input);
  const double d = std::hypot(q[0] - r.peak[0], q[1] - r.peak[1]);
  return std::isfinite(d) ? d : INFINITY;
}

}  // namespace

std::array<long, 2> window_peak(const float* map, int h, int w, double gx, double gy, int search) {
  const long cx = std::lround(gx), cy = std::lround(gy);
  const long x0 = std::max<long>(0, cx - search), x1 = std::min<long>(w - 1, cx + search);
  const long y0 = std::max<long>(0, cy - search), y1 = std::min<long>(h - 1, cy + search);
  long bx = x0, by = y0;
  for (long yy = y0; yy <= y1; ++yy)
    for (long xx = x0; xx <= x1; ++xx)
      if (map[yy * w + xx] > map[by * w + bx]) bx = xx, by = yy;
  return {bx, by};
}

std::array<double, 2> refined_window_peak(const float* map, int h, int w, double gx, double gy,
                                          int search, float* value, SubPixel sub) {
  const auto [bx, by] = window_peak(map, h, w, gx, gy, search);
  const auto at = [&](long y, long x) { return map[y * w + x]; };
  // lower, centre, higher neighbour on one axis -> the offset from the centre.
  const auto offset = [sub](double lo, double c, double hi) {
    if (sub == SubPixel::kQuarter) return hi > lo ? 0.25 : (hi < lo ? -0.25 : 0.0);
    const double curvature = lo - 2 * c + hi;
    return curvature < 0 ? std::clamp(0.5 * (lo - hi) / curvature, -0.5, 0.5) : 0.0;
  };
  double px = static_cast<double>(bx), py = static_cast<double>(by);
  if (bx > 0 && bx < w - 1) px += offset(at(by, bx - 1), at(by, bx), at(by, bx + 1));
  if (by > 0 && by < h - 1) py += offset(at(by - 1, bx), at(by, bx), at(by + 1, bx));
  if (value != nullptr) *value = at(by, bx);
  return {px, py};
}

std::array<double, 2> heat_projection(const std::array<double, 3>& X, const ViewInput& view,
                                      double heat_per_input) {
  const auto& c = view.camera;
  double xc[3];
  for (int i = 0; i < 3; ++i)
    xc[i] = c.R[i][0] * (X[0] - c.T[0]) + c.R[i][1] * (X[1] - c.T[1]) + c.R[i][2] * (X[2] - c.T[2]);
  if (!(xc[2] > 0)) return {NAN, NAN};
  const double y0 = xc[0] / xc[2], y1 = xc[1] / xc[2];
  const double r2 = y0 * y0 + y1 * y1;
  const double radial = 1 + c.k[0] * r2 + c.k[1] * r2 * r2 + c.k[2] * r2 * r2 * r2;
  const double corr = radial + 2 * (c.p[0] * y1 + c.p[1] * y0);
  const double u = (y0 * corr + c.p[1] * r2) * c.fx + c.cx;
  const double q = (y1 * corr + c.p[0] * r2) * c.fy + c.cy;
  const auto& a = view.affine;
  return {(a[0] * u + a[1] * q + a[2]) * heat_per_input,
          (a[3] * u + a[4] * q + a[5]) * heat_per_input};
}

bool peak_ray(const std::array<double, 2>& peak, std::size_t view_index, const ViewInput& view,
              double input_per_heat, PeakRay& out) {
  const double ix = peak[0] * input_per_heat, iy = peak[1] * input_per_heat;
  const auto& a = view.affine;
  const double det = a[0] * a[4] - a[1] * a[3];
  if (det == 0) return false;
  const double u = (a[4] * (ix - a[2]) - a[1] * (iy - a[5])) / det;
  const double q = (-a[3] * (ix - a[2]) + a[0] * (iy - a[5])) / det;
  const auto& c = view.camera;
  out.view = view_index;
  out.ray = undistort(c, (u - c.cx) / c.fx, (q - c.cy) / c.fy);
  out.peak = peak;
  return true;
}

bool rays_point(const std::vector<PeakRay>& rays, unsigned mask,
                const std::vector<ViewInput>& views, std::array<double, 3>& X) {
  // Rows (x r3 - r1) . (X - T) = 0 and (y r3 - r2) . (X - T) = 0 of each ray.
  cv::Matx33d A = cv::Matx33d::zeros();
  cv::Vec3d b(0, 0, 0);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (!(mask >> i & 1u)) continue;
    const auto& c = views[rays[i].view].camera;
    for (int r = 0; r < 2; ++r) {
      cv::Vec3d row;
      for (int k = 0; k < 3; ++k) row[k] = rays[i].ray[r] * c.R[2][k] - c.R[r][k];
      const double rhs = row.dot(cv::Vec3d(c.T[0], c.T[1], c.T[2]));
      A += row * row.t();
      b += row * rhs;
    }
  }
  cv::Vec3d P;
  if (!cv::solve(A, b, P, cv::DECOMP_SVD) || !std::isfinite(P[0]) || !std::isfinite(P[1]) ||
      !std::isfinite(P[2]))
    return false;
  X = {P[0], P[1], P[2]};
  return true;
}

bool consensus_point(const std::vector<PeakRay>& rays, const std::vector<ViewInput>& views,
                     double heat_per_input, double inlier_heat_px, RayConsensus& out) {
  if (rays.size() < 2 || rays.size() > 16) return false;
  unsigned best_mask = 0;
  int best_count = 0;
  double best_cost = INFINITY;
  for (std::size_t a = 0; a < rays.size(); ++a) {
    for (std::size_t b = a + 1; b < rays.size(); ++b) {
      std::array<double, 3> P;
      if (!rays_point(rays, (1u << a) | (1u << b), views, P)) continue;
      unsigned mask = 0;
      int count = 0;
      double cost = 0;
      for (std::size_t i = 0; i < rays.size(); ++i) {
        const double d = reprojection(P, rays[i], views, heat_per_input);
        if (d <= inlier_heat_px || i == a || i == b) {
          mask |= 1u << i;
          cost += d * d;
          count += d <= inlier_heat_px ? 1 : 0;
        }
      }
      if (count > best_count || (count == best_count && cost < best_cost))
        best_mask = mask, best_count = count, best_cost = cost;
    }
  }
  if (best_mask == 0 || !rays_point(rays, best_mask, views, out.point)) return false;
  out.mask = best_mask;
  out.inliers = 0;
  for (std::size_t i = 0; i < rays.size(); ++i)
    if ((best_mask >> i & 1u) &&
        reprojection(out.point, rays[i], views, heat_per_input) <= inlier_heat_px)
      ++out.inliers;
  return true;
}

int refine_joints(float* xyz, int joints, const std::vector<const float*>& maps, int h, int w,
                  const std::vector<ViewInput>& views, double heat_per_input,
                  const HeatmapRefinement& o, std::vector<PeakRay>& rays) {
  if (maps.size() != views.size() || views.size() < 2 || views.size() > 16 || h <= 0 || w <= 0)
    return 0;
  const int need = std::max(2, o.min_views);
  int moved = 0;
  // One try at joint j with a window of `search` pixels; true when the joint moved.
  const auto attempt = [&](int j, int search, double max_shift) {
    float* p = xyz + 3 * j;
    const std::array<double, 3> X{p[0], p[1], p[2]};
    rays.clear();
    for (std::size_t v = 0; v < views.size(); ++v) {
      if (maps[v] == nullptr) continue;
      const auto g = heat_projection(X, views[v], heat_per_input);
      if (!(g[0] >= 0 && g[0] <= w - 1 && g[1] >= 0 && g[1] <= h - 1)) continue;
      float height = 0;
      const auto peak = refined_window_peak(maps[v] + static_cast<std::size_t>(j) * h * w, h, w,
                                            g[0], g[1], search, &height, SubPixel::kParabola);
      if (!(height >= o.min_peak)) continue;
      PeakRay r;
      if (peak_ray(peak, v, views[v], 1.0 / heat_per_input, r)) rays.push_back(r);
    }
    if (static_cast<int>(rays.size()) < need) return false;
    RayConsensus c;
    if (!consensus_point(rays, views, heat_per_input, o.inlier_px, c) || c.inliers < need)
      return false;
    const double shift = std::sqrt((c.point[0] - X[0]) * (c.point[0] - X[0]) +
                                   (c.point[1] - X[1]) * (c.point[1] - X[1]) +
                                   (c.point[2] - X[2]) * (c.point[2] - X[2]));
    if (!(shift <= max_shift)) return false;
    for (int k = 0; k < 3; ++k) p[k] = static_cast<float>(c.point[k]);
    return true;
  };
  for (int j = 0; j < joints; ++j) {
    if (attempt(j, o.search_px, o.max_shift_mm) ||
        (o.retry_search_px > 0 && attempt(j, o.retry_search_px, o.retry_max_shift_mm)))
      ++moved;
  }
  return moved;
}

int refine_joints(float* xyz, int joints, const std::vector<const float*>& maps, int h, int w,
                  const std::vector<ViewInput>& views, double heat_per_input,
                  const HeatmapRefinement& options) {
  std::vector<PeakRay> scratch;
  return refine_joints(xyz, joints, maps, h, w, views, heat_per_input, options, scratch);
}

}  // namespace mvpd::inference
