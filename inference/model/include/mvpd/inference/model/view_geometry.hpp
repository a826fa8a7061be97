// Per-view camera data in the form MvP's network consumes it, and the official crop geometry
// (lib/utils/transforms.py get_scale / get_affine_transform). LibTorch-free, so callers outside
// the torch translation units can build it. Pure functions, thread-safe, never block.
#pragma once

#include <array>

namespace mvpd::inference {

// One view as lib/dataset/panoptic.py hands it to the model (world frame = model frame, mm).
struct ViewCamera {
  std::array<std::array<double, 3>, 3> R{};  // world -> camera rotation (camera_R / camera.R)
  std::array<double, 3> T{};                 // camera centre in world mm (camera.T)
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 3> k{};  // radial k1, k2, k3
  std::array<double, 2> p{};  // tangential p1, p2
  int width = 0;              // raw image size, pixels (2 * meta['center'])
  int height = 0;
};

// Row-major 2x3 affine, raw image pixel -> network image pixel.
using Affine2x3 = std::array<double, 6>;

// get_scale((w, h), image_size): pads the short side to the network aspect, /200, float32.
std::array<float, 2> official_scale(int raw_width, int raw_height, int net_width, int net_height);

// get_affine_transform(center=(w/2, h/2), scale, rot=0, output_size): three float32 point pairs,
// solved in double like cv::getAffineTransform.
Affine2x3 official_affine(int raw_width, int raw_height, int net_width, int net_height);

// The same for an explicit centre/scale (as stored in the fixtures' meta).
Affine2x3 official_affine(const std::array<double, 2>& center, const std::array<float, 2>& scale,
                          int net_width, int net_height);

struct ViewInput {
  ViewCamera camera;
  Affine2x3 affine{};  // raw -> network image (meta['affine_trans'] rows 0-1)
};

}  // namespace mvpd::inference
