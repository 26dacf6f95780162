// Vial kinematics against finite differences of R(t) (docs/model.md, vial motion).
#include <gtest/gtest.h>

#include <cmath>

#include "kinematics.h"

using namespace millviz;

namespace {
Eigen::Matrix3d R(const VialMotionParams& p, double t) { return vial_frame_state(p, t).rotation; }

Eigen::Vector3d vee(const Eigen::Matrix3d& W) { return {W(2, 1), W(0, 2), W(1, 0)}; }

VialMotionParams paper() {
  VialMotionParams p;
  p.frequency_hz = 14.6;
  p.theta0_rad = p.alpha0_rad = 15.0 * M_PI / 180.0;
  p.arm_length_m = 0.10;
  return p;
}
}  // namespace

TEST(Kinematics, OmegaMatchesFiniteDifferenceOfRotation) {
  for (double phase : {0.0, 0.7}) {
    auto p = paper();
    p.phase_rad = phase;
    for (double t : {0.0, 0.0123, 0.031, 0.05}) {
      const double h = 1e-6;
      const Eigen::Matrix3d dR = (R(p, t + h) - R(p, t - h)) / (2 * h);
      const Eigen::Vector3d omega_fd = vee(R(p, t).transpose() * dR);  // R^T dR/dt = [Omega]x
      const auto s = vial_frame_state(p, t);
      EXPECT_LT((omega_fd - s.omega).norm(), 1e-6 * (1 + s.omega.norm())) << "t = " << t;
      const Eigen::Vector3d domega = (vial_frame_state(p, t + h).omega - vial_frame_state(p, t - h).omega) / (2 * h);
      EXPECT_LT((domega - s.omega_dot).norm(), 1e-5 * (1 + s.omega_dot.norm())) << "t = " << t;
    }
  }
}

TEST(Kinematics, CentreAccelerationMatchesSecondDifference) {
  auto p = paper();
  for (double t : {0.0, 0.01, 0.02, 0.0421}) {
    const double h = 1e-5;
    const Eigen::Vector3d r0 = Eigen::Vector3d::Zero();
    const Eigen::Vector3d acc_fd =
        (inertial_position(p, t + h, r0) - 2 * inertial_position(p, t, r0) + inertial_position(p, t - h, r0)) / (h * h);
    const auto s = vial_frame_state(p, t);
    // a body at rest at the centre feels minus the (body-frame) acceleration of the centre
    const Eigen::Vector3d acc = -(s.rotation * fictitious_acceleration(p, s, r0, Eigen::Vector3d::Zero()));
    EXPECT_LT((acc - acc_fd).norm(), 1e-4 * acc.norm() + 1e-3) << "t = " << t;
  }
}

TEST(Kinematics, PeakCentreAccelerationIs22_5gAt14_6Hz) {
  const auto p = paper();
  const double w = 2 * M_PI * p.frequency_hz;
  const double analytic = p.arm_length_m * p.theta0_rad * w * w;  // L theta0 w^2
  EXPECT_NEAR(analytic / 9.80665, 22.46, 0.01);
  // The sampled peak includes the centripetal and alpha terms, so it is at least the tangential one.
  const double peak = peak_centre_acceleration(p);
  EXPECT_GE(peak, analytic * 0.999);
  EXPECT_LT(peak, analytic * 1.1);
}

TEST(Kinematics, ClockStartsAtAnInversionPoint) {
  const auto s = vial_frame_state(paper(), 0.0);
  EXPECT_EQ(s.omega.norm(), 0.0);  // theta_dot = alpha_dot = 0 at t = 0
  const auto half = vial_frame_state(paper(), 0.5 / 14.6);
  EXPECT_LT(half.omega.norm(), 1e-12);
}
