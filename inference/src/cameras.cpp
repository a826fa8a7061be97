#include "mvpd/inference/cameras.hpp"

namespace mvpd::inference {

ViewCamera to_view_camera(const calib::Camera& camera) {
  ViewCamera v;
  v.R = camera.R;
  v.T = camera.center();
  v.fx = camera.fx();
  v.fy = camera.fy();
  v.cx = camera.cx();
  v.cy = camera.cy();
  v.k = {camera.dist[0], camera.dist[1], camera.dist[4]};
  v.p = {camera.dist[2], camera.dist[3]};
  v.width = camera.width;
  v.height = camera.height;
  return v;
}

}  // namespace mvpd::inference
