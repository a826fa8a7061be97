// The per-joint filters on their own: One Euro (Casiez et al. 2012) and the constant-velocity
// Kalman filter, with variable time steps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mvpd/tracking/filters.hpp"

using namespace mvpd::tracking;

namespace {

// The first-order low-pass factor of Casiez et al., eq. 2, written independently.
double casiez_alpha(double rate_hz, double cutoff_hz) {
  const double te = 1.0 / rate_hz, tau = 1.0 / (2 * 3.14159265358979323846 * cutoff_hz);
  return 1.0 / (1.0 + tau / te);
}

}  // namespace

// Hand-computed two steps on one axis: catches a wrong alpha, the derivative taken against the
// raw instead of the filtered previous value, or the speed term missing from the cutoff.
TEST(OneEuro, MatchesThePaperOnTwoSteps) {
  OneEuroOptions o;
  o.min_cutoff_hz = 1.0;
  o.beta_per_mm = 0.01;
  o.d_cutoff_hz = 2.0;
  OneEuroFilter f;
  f.reset({0, 0, 0});
  const double dt = 0.04;  // 25 Hz
  // Step 1: z = 10. dx = 250 mm/s, dx_hat = a_d * 250; cutoff = 1 + 0.01 * dx_hat.
  const double ad = casiez_alpha(25, 2.0);
  const double dx1 = ad * 250.0;
  const double a1 = casiez_alpha(25, 1.0 + 0.01 * dx1);
  const double x1 = a1 * 10.0;
  f.update({10, 0, 0}, dt, o);
  EXPECT_NEAR(f.velocity()[0], dx1, 1e-9);
  EXPECT_NEAR(f.position()[0], x1, 1e-9);
  // Step 2 after 0.1 s (a dropped frame or two): z = 20.
  const double ad2 = casiez_alpha(10, 2.0);
  const double dx2 = ad2 * (20.0 - x1) / 0.1 + (1 - ad2) * dx1;
  const double a2 = casiez_alpha(10, 1.0 + 0.01 * dx2);
  const double x2 = a2 * 20.0 + (1 - a2) * x1;
  f.update({20, 0, 0}, 0.1, o);
  EXPECT_NEAR(f.velocity()[0], dx2, 1e-9);
  EXPECT_NEAR(f.position()[0], x2, 1e-9);
  EXPECT_EQ(f.position()[1], 0.0);
}

// The cutoff follows the 3D speed: catches per-axis cutoffs (a diagonal motion would be smoothed
// differently from an axis-aligned one of the same speed).
TEST(OneEuro, DiagonalMotionSmoothedLikeAxisMotion) {
  OneEuroOptions o;
  OneEuroFilter axis, diag;
  axis.reset({0, 0, 0});
  diag.reset({0, 0, 0});
  const double s = 1.0 / std::sqrt(2.0);
  for (int i = 1; i <= 50; ++i) {
    const double d = 40.0 * i;  // 1 m/s at 25 Hz
    axis.update({d, 0, 0}, 0.04, o);
    diag.update({d * s, d * s, 0}, 0.04, o);
  }
  EXPECT_NEAR(axis.position()[0], std::hypot(diag.position()[0], diag.position()[1]), 1e-6);
}

// A constant velocity is followed without lag once the velocity is learnt, whatever the time
// steps: catches a fixed-dt transition matrix or a covariance that ignores dt.
TEST(Kalman, ConstantVelocityWithIrregularStepsHasNoLag) {
  KalmanOptions o;
  KalmanCvFilter f;
  f.reset({0, 0, 0}, o);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> step(0.01, 0.2);
  double t = 0;
  for (int i = 0; i < 200; ++i) {
    const double dt = step(rng);
    t += dt;
    f.predict(dt, o);
    f.correct({1400 * t, -300 * t, 5}, 1.0, o);
  }
  EXPECT_NEAR(f.position()[0], 1400 * t, 0.5);
  EXPECT_NEAR(f.position()[1], -300 * t, 0.5);
  EXPECT_NEAR(f.velocity()[0], 1400, 2);
  EXPECT_NEAR(f.velocity()[1], -300, 2);
}

// A low weight (low joint confidence, broken bone) must mean a smaller step towards the
// measurement: catches the noise being multiplied, not divided, by the weight.
TEST(Kalman, LowWeightMovesLess) {
  KalmanOptions o;
  KalmanCvFilter full, weak;
  for (auto* f : {&full, &weak}) {
    f->reset({0, 0, 0}, o);
    for (int i = 0; i < 20; ++i) {
      f->predict(0.04, o);
      f->correct({0, 0, 0}, 1.0, o);
    }
    f->predict(0.04, o);
  }
  full.correct({100, 0, 0}, 1.0, o);
  weak.correct({100, 0, 0}, 0.1, o);
  EXPECT_GT(full.position()[0], 2 * weak.position()[0]);
  EXPECT_GT(weak.position()[0], 0.0);
}

// A long gap grows the uncertainty, so the first measurement after it is trusted: catches a
// covariance that does not grow with dt (the filter would crawl to a person who moved).
TEST(Kalman, UncertaintyGrowsOverAGap) {
  KalmanOptions o;
  KalmanCvFilter f;
  f.reset({0, 0, 0}, o);
  for (int i = 0; i < 50; ++i) {
    f.predict(0.04, o);
    f.correct({0, 0, 0}, 1.0, o);
  }
  const double settled = f.position_variance();
  f.predict(2.0, o);
  EXPECT_GT(f.position_variance(), 100 * settled);
  f.correct({1000, 0, 0}, 1.0, o);
  EXPECT_GT(f.position()[0], 950.0);
  EXPECT_TRUE(std::isfinite(f.velocity()[0]));
}
