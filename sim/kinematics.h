// Vial kinematics of the SPEX 8000 (docs/model.md, vial motion): the vial rotates rigidly about the
// fulcrum O, R(t) = R_Y(theta) R_Z(alpha), theta = theta0 cos(w t), alpha = alpha0 cos(k_alpha w t + phi),
// w = 2 pi nu. A body point r (vial axes) sits at R(t) (L e_z + r) in the inertial frame.
// Stateless: every quantity is a function of time.
#pragma once

#include <Eigen/Dense>

namespace millviz {

struct VialMotionParams {
  double frequency_hz = 14.6;     // [Hz] nu
  double theta0_rad = 0.2617993877991494;  // [rad]
  double alpha0_rad = 0.2617993877991494;  // [rad]
  double arm_length_m = 0.10;     // [m] L
  double phase_rad = 0.0;         // [rad] phi
  double k_alpha = 1.0;           // [-]
  Eigen::Vector3d gravity_inertial_m_s2 = Eigen::Vector3d::Zero();  // [m/s^2]
};

// Everything the equations of motion need at one instant.
struct VialFrameState {
  Eigen::Matrix3d rotation;       // R(t): vial axes -> inertial axes
  Eigen::Vector3d omega;          // [rad/s] body-frame angular velocity Omega
  Eigen::Vector3d omega_dot;      // [rad/s^2] body-frame angular acceleration
  Eigen::Vector3d gravity_body;   // [m/s^2] R^T g
  double theta_rad, alpha_rad;    // swing angles
};

VialFrameState vial_frame_state(const VialMotionParams& p, double t_s);

// Inertial position [m] of a body point r (vial axes) at time t: R(t) (L e_z + r).
Eigen::Vector3d inertial_position(const VialMotionParams& p, double t_s, const Eigen::Vector3d& r_body);

// Fictitious acceleration [m/s^2] in the vial frame of a body at r with vial-frame velocity v:
// -[Omega_dot x rho + Omega x (Omega x rho) + 2 Omega x v] + R^T g, rho = L e_z + r.
Eigen::Vector3d fictitious_acceleration(const VialMotionParams& p, const VialFrameState& s,
                                        const Eigen::Vector3d& r_body, const Eigen::Vector3d& v_body);

// The vial-frame acceleration as an affine map a = c + A r + B v (used by the step loop, which
// evaluates it for every body): A = -([Omega_dot]x + [Omega]x^2), B = -2 [Omega]x, c = L A e_z + g_body.
struct FictitiousMap {
  double c[3];
  double A[3][3];
  double B[3][3];
};
FictitiousMap fictitious_map(const VialMotionParams& p, const VialFrameState& s);

// Peak vial-centre acceleration over a period [m/s^2], sampled (for `check`).
double peak_centre_acceleration(const VialMotionParams& p, int samples = 4096);

}  // namespace millviz
