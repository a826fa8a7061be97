#include "mvpd/tracking/filters.hpp"

#include <algorithm>
#include <cmath>

namespace mvpd::tracking {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// Smoothing factor of a first-order low-pass with cutoff fc_hz sampled dt_s apart (Casiez et
// al., eq. 2 with tau = 1 / (2 pi fc)).
double alpha(double dt_s, double fc_hz) {
  const double tau = 1.0 / (kTwoPi * fc_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

}  // namespace

void OneEuroFilter::reset(const Vec3d& z) {
  x_ = z;
  dx_ = {0, 0, 0};
}

const Vec3d& OneEuroFilter::update(const Vec3d& z, double dt_s, const OneEuroOptions& o) {
  const double ad = alpha(dt_s, o.d_cutoff_hz);
  double speed2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double raw = (z[k] - x_[k]) / dt_s;
    dx_[k] = ad * raw + (1 - ad) * dx_[k];
    speed2 += dx_[k] * dx_[k];
  }
  const double a = alpha(dt_s, o.min_cutoff_hz + o.beta_per_mm * std::sqrt(speed2));
  for (int k = 0; k < 3; ++k) x_[k] = a * z[k] + (1 - a) * x_[k];
  return x_;
}

void KalmanCvFilter::reset(const Vec3d& z, const KalmanOptions& o) {
  p_ = z;
  v_ = {0, 0, 0};
  pp_ = o.measurement_noise_mm * o.measurement_noise_mm;
  pv_ = 0;
  vv_ = o.initial_velocity_std_mm_s * o.initial_velocity_std_mm_s;
}

void KalmanCvFilter::predict(double dt, const KalmanOptions& o) {
  for (int k = 0; k < 3; ++k) p_[k] += v_[k] * dt;
  // P = F P F' + Q, F = [[1, dt], [0, 1]], Q = q [[dt^4/4, dt^3/2], [dt^3/2, dt^2]] (discrete
  // white-noise acceleration of variance q).
  const double q = o.process_noise_mm_s2 * o.process_noise_mm_s2;
  const double dt2 = dt * dt;
  pp_ += 2 * dt * pv_ + dt2 * vv_ + q * dt2 * dt2 / 4;
  pv_ += dt * vv_ + q * dt2 * dt / 2;
  vv_ += q * dt2;
}

void KalmanCvFilter::correct(const Vec3d& z, double w, const KalmanOptions& o) {
  const double r = o.measurement_noise_mm * o.measurement_noise_mm / std::max(w, 1e-6);
  const double s = pp_ + r;
  const double kp = pp_ / s, kv = pv_ / s;
  for (int k = 0; k < 3; ++k) {
    const double innovation = z[k] - p_[k];
    p_[k] += kp * innovation;
    v_[k] += kv * innovation;
  }
  const double pp = pp_, pv = pv_;
  pp_ = (1 - kp) * pp;
  pv_ = (1 - kp) * pv;
  vv_ -= kv * pv;
}

}  // namespace mvpd::tracking
