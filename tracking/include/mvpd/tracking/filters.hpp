// The per-joint smoothers the tracker runs, exposed for tests and for anyone who wants to smooth
// a single point stream: a One Euro filter and a constant-velocity Kalman filter over a 3D point,
// both driven by the real time between measurements (variable rates, dropped frames).
//
// Plain values (a few doubles each): no allocation, no locks, never block, never throw. Time
// steps are seconds and must be > 0 (the tracker clamps them); positions are mm.
#pragma once

#include <array>

#include "mvpd/tracking/options/options.hpp"

namespace mvpd::tracking {

using Vec3d = std::array<double, 3>;

// One Euro filter of one 3D point. The cutoff is shared by the three axes and follows the norm
// of the filtered velocity, so a joint moving diagonally is smoothed like one moving along an
// axis (Casiez et al. filter each axis on its own).
class OneEuroFilter {
 public:
  void reset(const Vec3d& z);
  // One measurement dt_s after the previous one; returns the filtered position.
  const Vec3d& update(const Vec3d& z, double dt_s, const OneEuroOptions& o);
  const Vec3d& position() const { return x_; }
  const Vec3d& velocity() const { return dx_; }  // mm/s, low-passed at d_cutoff_hz

 private:
  Vec3d x_{}, dx_{};
};

// Constant-velocity Kalman filter of one 3D point: per axis a (position, velocity) state with
// white-noise acceleration; the three axes share one covariance because they share their noise.
class KalmanCvFilter {
 public:
  void reset(const Vec3d& z, const KalmanOptions& o);
  // Moves the state dt_s forward (covariance grows with dt_s; position by velocity * dt_s).
  void predict(double dt_s, const KalmanOptions& o);
  // Corrects with measurement z of weight w in (0, 1] (measurement variance noise^2 / w).
  void correct(const Vec3d& z, double w, const KalmanOptions& o);
  const Vec3d& position() const { return p_; }
  const Vec3d& velocity() const { return v_; }
  double position_variance() const { return pp_; }  // mm^2, per axis

 private:
  Vec3d p_{}, v_{};
  double pp_ = 0, pv_ = 0, vv_ = 0;  // symmetric covariance [[pp, pv], [pv, vv]]
};

}  // namespace mvpd::tracking
