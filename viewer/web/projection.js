// MvP's camera projection (lib/utils/cameras.py project_point_radial), as mvpd's C++
// calib::project_points computes it: x_c = R (X - C), divide by (z_c + 1e-5), radial (k1 k2 k3)
// and tangential (p1 p2) distortion, then K. Lengths in mm, as the scene document gives them.
// Pure functions, no three.js: the page checks them against the C++ projection of the scene's
// "check" points (data-projection-error).

// Projects world point `X` ([x, y, z], mm) into `cam` (scene camera: K, dist, R, center).
// Returns [u, v, z_c]: pixel and depth in the camera (z_c <= 0: behind the camera).
export function projectPoint(cam, X) {
  const R = cam.R, C = cam.center, d = cam.dist, K = cam.K;
  const dx = X[0] - C[0], dy = X[1] - C[1], dz = X[2] - C[2];
  const xc = R[0][0] * dx + R[0][1] * dy + R[0][2] * dz;
  const yc = R[1][0] * dx + R[1][1] * dy + R[1][2] * dz;
  const zc = R[2][0] * dx + R[2][1] * dy + R[2][2] * dz;
  const x = xc / (zc + 1e-5), y = yc / (zc + 1e-5);
  const r2 = x * x + y * y;
  const radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const tan = d[2] * y + d[3] * x;
  const xd = x * (radial + 2 * tan) + d[3] * r2;
  const yd = y * (radial + 2 * tan) + d[2] * r2;
  return [K[0][0] * xd + K[0][1] * yd + K[0][2], K[1][1] * yd + K[1][2], zc];
}

// World position (mm) of the pixel (u, v) at depth `depth` mm along the optical axis, ignoring
// distortion (for drawing the frustum): X = R^T (depth * K^-1 [u v 1]) + C.
export function unprojectPixel(cam, u, v, depth) {
  const K = cam.K, R = cam.R, C = cam.center;
  const yn = (v - K[1][2]) / K[1][1];
  const xn = (u - K[0][2] - K[0][1] * yn) / K[0][0];
  const xc = [xn * depth, yn * depth, depth];
  return [0, 1, 2].map((k) => R[0][k] * xc[0] + R[1][k] * xc[1] + R[2][k] * xc[2] + C[k]);
}

// The largest distance (pixels) between this projection and the C++ one over the scene's
// cameras' check points.
export function projectionError(scene) {
  let worst = 0;
  for (const cam of scene.cameras) {
    if (!cam.check) continue;
    const [u, v] = projectPoint(cam, cam.check.world);
    worst = Math.max(worst, Math.hypot(u - cam.check.pixel[0], v - cam.check.pixel[1]));
  }
  return worst;
}
