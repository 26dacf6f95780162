#include "kinematics.h"
#include "constants.h"

#include <cmath>

namespace millviz {

namespace {
constexpr double kTwoPi = 2 * kPi;

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}
}  // namespace

VialFrameState vial_frame_state(const VialMotionParams& p, double t) {
  const double w = kTwoPi * p.frequency_hz;  // [rad/s]
  const double wa = p.k_alpha * w;
  // theta = theta0 cos(w t) and its derivatives
  const double th = p.theta0_rad * std::cos(w * t);
  const double thd = -p.theta0_rad * w * std::sin(w * t);
  const double thdd = -p.theta0_rad * w * w * std::cos(w * t);
  // alpha = alpha0 cos(k_alpha w t + phi)
  const double al = p.alpha0_rad * std::cos(wa * t + p.phase_rad);
  const double ald = -p.alpha0_rad * wa * std::sin(wa * t + p.phase_rad);
  const double aldd = -p.alpha0_rad * wa * wa * std::cos(wa * t + p.phase_rad);
  const double ct = std::cos(th), st = std::sin(th), ca = std::cos(al), sa = std::sin(al);
  Eigen::Matrix3d ry, rz;
  ry << ct, 0, st, 0, 1, 0, -st, 0, ct;  // R_Y(theta)
  rz << ca, -sa, 0, sa, ca, 0, 0, 0, 1;  // R_Z(alpha)
  VialFrameState s;
  s.rotation = ry * rz;
  s.theta_rad = th;
  s.alpha_rad = al;
  // Omega = (thd sin a, thd cos a, ad), from R^T dR/dt = [Omega]x.
  s.omega = Eigen::Vector3d(thd * sa, thd * ca, ald);
  s.omega_dot = Eigen::Vector3d(thdd * sa + thd * ald * ca, thdd * ca - thd * ald * sa, aldd);
  s.gravity_body = s.rotation.transpose() * p.gravity_inertial_m_s2;
  // the fulcrum's translation d = a cos(w t + phi_lat) e_y and its derivatives [m], [m/s], [m/s^2]
  const double ph = w * t + p.lateral_phase_rad, a = p.lateral_amplitude_m;
  s.fulcrum_position = Eigen::Vector3d(0, a * std::cos(ph), 0);
  s.fulcrum_velocity = Eigen::Vector3d(0, -a * w * std::sin(ph), 0);
  s.fulcrum_accel_body = s.rotation.transpose() * Eigen::Vector3d(0, -a * w * w * std::cos(ph), 0);
  return s;
}

Eigen::Vector3d inertial_position(const VialMotionParams& p, double t, const Eigen::Vector3d& r) {
  const VialFrameState s = vial_frame_state(p, t);
  return s.fulcrum_position + s.rotation * (Eigen::Vector3d(0, 0, p.arm_length_m) + r);
}

Eigen::Vector3d fictitious_acceleration(const VialMotionParams& p, const VialFrameState& s,
                                        const Eigen::Vector3d& r, const Eigen::Vector3d& v) {
  const Eigen::Vector3d rho = Eigen::Vector3d(0, 0, p.arm_length_m) + r;
  return -(s.omega_dot.cross(rho) + s.omega.cross(s.omega.cross(rho)) + 2.0 * s.omega.cross(v)) + s.gravity_body -
         s.fulcrum_accel_body;  // a translating frame's origin: -R^T d'' (zero in the paper's motion)
}

FictitiousMap fictitious_map(const VialMotionParams& p, const VialFrameState& s) {
  const Eigen::Matrix3d W = cross_matrix(s.omega);
  const Eigen::Matrix3d A = -(cross_matrix(s.omega_dot) + W * W);
  const Eigen::Matrix3d B = -2.0 * W;
  const Eigen::Vector3d c = p.arm_length_m * A.col(2) + s.gravity_body - s.fulcrum_accel_body;
  FictitiousMap m;
  for (int i = 0; i < 3; ++i) {
    m.c[i] = c(i);
    for (int j = 0; j < 3; ++j) {
      m.A[i][j] = A(i, j);
      m.B[i][j] = B(i, j);
    }
  }
  return m;
}

double peak_centre_acceleration(const VialMotionParams& p, int samples) {
  double peak = 0;
  const double T = 1.0 / p.frequency_hz;
  for (int i = 0; i < samples; ++i) {
    const double t = T * i / samples;
    auto s = vial_frame_state(p, t);
    VialMotionParams q = p;
    q.gravity_inertial_m_s2.setZero();
    // inertial acceleration of the centre = -(fictitious acceleration of a body at rest there)
    peak = std::max(peak, fictitious_acceleration(q, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).norm());
  }
  return peak;
}

}  // namespace millviz
