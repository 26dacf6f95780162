// Normal contact law (Eq. (1) of the paper): N = -kappa eps - gamma d(eps)/dt, linear spring-dashpot,
// and the analysis of one contact class: analytic restitution and contact time, explicit stability,
// and the exact propagator used by the unconditionally stable wall scheme.
#pragma once

#include <string>

namespace millviz {

// Repulsive normal force [N] for overlap delta [m] (> 0) and overlap rate delta_dot [m/s].
// no_attraction clips the force at zero (docs/model.md, contact end).
inline double normal_force(double kappa, double gamma, double delta, double delta_dot, bool no_attraction) {
  const double f = kappa * delta + gamma * delta_dot;  // Eq. (1), sign: positive pushes the bodies apart
  return (no_attraction && f < 0.0) ? 0.0 : f;
}

// Exact solution operator of m s'' = -kappa s - gamma s' over a time tau, acting on (s, s').
struct Propagator {
  double p11 = 1, p12 = 0, p21 = 0, p22 = 1;
};
Propagator oscillator_propagator(double omega0_rad_s, double zeta, double tau_s);

// A linear spring-dashpot acting on a body through a flat (locally) wall, integrated exactly.
// The coordinate s is the surface gap [m] (s < 0: overlap), w = ds/dt [m/s].
struct WallLaw {
  double kappa = 0, gamma = 0, mass = 0;  // [kg/s^2], [kg/s], [kg]
  double omega0 = 0, zeta = 0;            // [rad/s], [-]
  bool no_attraction = false;
  double dt = 0;                          // [s] step for which `full` is cached
  Propagator full;                        // propagator over dt
  void init(double kappa, double gamma, double mass, double dt, bool no_attraction);
};

// Advances (s, w) over tau [s] under a constant acceleration f [m/s^2] along +s (the body's other
// forces, normal component), with free motion outside contact and the exact forced damped oscillator
// in contact, switching at the entry and exit events. Returns the energy dissipated [J].
double wall_flow(const WallLaw& law, double tau, double& s, double& w, double f = 0.0);

// Explicit velocity-Verlet scheme of millviz applied to one contact in isolation: the dashpot is
// evaluated with the half-step velocity (as LAMMPS does).
struct ContactAnalysis {
  double kappa = 0, gamma = 0, m_eff = 0;  // [kg/s^2], [kg/s], [kg]
  double omega0 = 0;        // [rad/s] sqrt(kappa / m_eff)
  double zeta = 0;          // [-] gamma / (2 sqrt(kappa m_eff))
  double restitution = 0;   // [-] analytic, contact ending at zero overlap (0 when overdamped)
  double contact_time = 0;  // [s] analytic, pi / omega_d (infinite when overdamped)
  double omega0_dt = 0;     // [-]
  double gamma_dt_m = 0;    // [-] gamma dt / m_eff
  double explicit_dt_max = 0;  // [s] largest dt at which the explicit scheme is stable
  bool explicit_stable = false;
};
ContactAnalysis analyse_contact(double kappa, double gamma, double m_eff, double dt);

// Spectral radius of the explicit scheme's one-step map for an in-contact linear oscillator.
double explicit_spectral_radius(double kappa, double gamma, double m_eff, double dt);

// Restitution and contact time of one binary collision integrated numerically over the contact:
// `exact` uses wall_flow, otherwise the explicit scheme; the entry phase within the first step is
// averaged over `phases` values. Used by `check` and by the tests.
struct NumericalCollision {
  double restitution = 0;   // [-]
  double contact_time = 0;  // [s] (crossings interpolated within the step)
};
NumericalCollision numerical_collision(double kappa, double gamma, double m_eff, double dt, bool exact,
                                       bool no_attraction, int phases = 16);

}  // namespace millviz
