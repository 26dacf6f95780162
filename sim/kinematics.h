// Vial kinematics of the SPEX 8000 (docs/model.md, vial motion): the vial rotates rigidly about the
// fulcrum O, R(t) = R_Y(theta) R_Z(alpha), theta = theta0 cos(w t), alpha = alpha0 cos(k_alpha w t + phi),
// w = 2 pi nu. A body point r (vial axes) sits at d(t) + R(t) (L e_z + r) in the inertial frame, where the
// fulcrum's translation d(t) = a cos(w t + phi_lat) e_y (inertial y, sideways to the vial's axis at rest)
// is zero in the paper's motion (a = 0) and a study's variant otherwise.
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
  double lateral_amplitude_m = 0.0;  // [m] a of the fulcrum's translation d(t) (0: the paper's motion)
  double lateral_phase_rad = 0.0;    // [rad] phi_lat
  Eigen::Vector3d gravity_inertial_m_s2 = Eigen::Vector3d::Zero();  // [m/s^2]
};

// Everything the equations of motion need at one instant.
struct VialFrameState {
  Eigen::Matrix3d rotation;       // R(t): vial axes -> inertial axes
  Eigen::Vector3d omega;          // [rad/s] body-frame angular velocity Omega
  Eigen::Vector3d omega_dot;      // [rad/s^2] body-frame angular acceleration
  Eigen::Vector3d gravity_body;   // [m/s^2] R^T g
  Eigen::Vector3d fulcrum_position, fulcrum_velocity;  // [m], [m/s] d(t) and d'(t), inertial axes
  Eigen::Vector3d fulcrum_accel_body;  // [m/s^2] R^T d''(t): the frame origin's acceleration in vial axes
  double theta_rad, alpha_rad;    // swing angles
};

VialFrameState vial_frame_state(const VialMotionParams& p, double t_s);

// Inertial position [m] of a body point r (vial axes) at time t: d(t) + R(t) (L e_z + r).
Eigen::Vector3d inertial_position(const VialMotionParams& p, double t_s, const Eigen::Vector3d& r_body);

// Fictitious acceleration [m/s^2] in the vial frame of a body at r with vial-frame velocity v:
// -[Omega_dot x rho + Omega x (Omega x rho) + 2 Omega x v] + R^T g - R^T d'', rho = L e_z + r.
Eigen::Vector3d fictitious_acceleration(const VialMotionParams& p, const VialFrameState& s,
                                        const Eigen::Vector3d& r_body, const Eigen::Vector3d& v_body);

// The vial-frame acceleration as an affine map a = c + A r + B v (used by the step loop, which
// evaluates it for every body): A = -([Omega_dot]x + [Omega]x^2), B = -2 [Omega]x, c = L A e_z + g_body - R^T d''.
struct FictitiousMap {
  double c[3];
  double A[3][3];
  double B[3][3];
};
FictitiousMap fictitious_map(const VialMotionParams& p, const VialFrameState& s);

// Peak vial-centre acceleration over a period [m/s^2], sampled (for `check`).
double peak_centre_acceleration(const VialMotionParams& p, int samples = 4096);

}  // namespace millviz
