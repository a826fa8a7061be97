// Joints from the backbone's 2-D heatmaps: the peak of a joint's heatmap near a point, taken back
// to the camera's undistorted ray, and the 3-D point of several views' rays (least squares, and a
// consensus as RANSAC over view pairs). Training measures its heatmaps with them (the backbone
// stage's triangulated errors); the pipeline can move a decoder joint onto the point its views
// agree on (HeatmapRefinement).
//
// LibTorch-free. Maps are row-major float arrays [h, w] in heatmap pixels (the model input scaled
// by the heatmap size). Pure functions: thread-safe, never block, no errors (a degenerate input
// gives false or NaN as documented).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "mvpd/inference/model/view_geometry.hpp"
#include "mvpd/inference/options/options.hpp"

namespace mvpd::inference {

// The highest pixel (x, y) of `map` [h, w] in the square of `search` pixels each way around the
// rounded (gx, gy), clipped to the map; the first in row order on ties.
std::array<long, 2> window_peak(const float* map, int h, int w, double gx, double gy, int search);

// How a peak pixel becomes a sub-pixel position: a quarter pixel towards the higher neighbour on
// each axis (SimpleBaselines' get_final_preds, what the training statistics report), or the
// vertex of the parabola through the pixel and its two neighbours on each axis (at most half a
// pixel; the quarter step's error is up to a quarter pixel, ~20 mm at 4.5 m on the demo rig).
enum class SubPixel { kQuarter, kParabola };

// window_peak(), refined to sub-pixel on each axis. `value`, when given, receives the peak
// pixel's height.
std::array<double, 2> refined_window_peak(const float* map, int h, int w, double gx, double gy,
                                          int search, float* value = nullptr,
                                          SubPixel sub = SubPixel::kQuarter);

// The world point X (mm) projected through view's camera (the official project_pose, with its
// distortion) and crop, in heatmap pixels (heat_per_input: heatmap pixels per input pixel);
// NaN behind the camera.
std::array<double, 2> heat_projection(const std::array<double, 3>& X, const ViewInput& view,
                                      double heat_per_input);

// One view's observation of a joint: its undistorted normalised ray and the heatmap peak it
// comes from (for the reprojection test).
struct PeakRay {
  std::size_t view = 0;
  std::array<double, 2> ray{};
  std::array<double, 2> peak{};
};

// The ray of a heatmap peak of `view` (heatmap -> input pixels -> raw pixels through the crop's
// inverse affine, then the distortion inverted); false for a singular crop.
bool peak_ray(const std::array<double, 2>& peak, std::size_t view_index, const ViewInput& view,
              double input_per_heat, PeakRay& out);

// The least-squares point of the rays whose bit is set in `mask` (DLT rows, solved by SVD);
// false when degenerate (fewer than two independent rays). `views` is indexed by PeakRay::view.
bool rays_point(const std::vector<PeakRay>& rays, unsigned mask,
                const std::vector<ViewInput>& views, std::array<double, 3>& X);

struct RayConsensus {
  std::array<double, 3> point{};  // world mm
  unsigned mask = 0;              // the rays it was solved from
  int inliers = 0;                // of those, the ones reprojecting within the radius
};

// RANSAC over view pairs (at most 16 rays): each pair's point and the rays reprojecting within
// `inlier_heat_px` of their peak; the pair with the most (fewest squared pixels on ties), then
// the point of those rays. With no second view in agreement, the pair whose own reprojection is
// smallest (inliers then counts only the pair's rays within the radius). False for fewer than
// two rays or no solvable pair.
bool consensus_point(const std::vector<PeakRay>& rays, const std::vector<ViewInput>& views,
                     double heat_per_input, double inlier_heat_px, RayConsensus& out);

// HeatmapRefinement (options.hpp): refines one person's J joints `xyz` (3 J floats, world mm) in
// place from `maps`: per view a [J, h, w] array, nullptr for an absent view. Returns the number of
// joints moved. `scratch` keeps its capacity between calls (the per-frame path allocates nothing
// once it holds one ray per view); the overload without it allocates its own.
int refine_joints(float* xyz, int joints, const std::vector<const float*>& maps, int h, int w,
                  const std::vector<ViewInput>& views, double heat_per_input,
                  const HeatmapRefinement& options, std::vector<PeakRay>& scratch);
int refine_joints(float* xyz, int joints, const std::vector<const float*>& maps, int h, int w,
                  const std::vector<ViewInput>& views, double heat_per_input,
                  const HeatmapRefinement& options);

}  // namespace mvpd::inference
