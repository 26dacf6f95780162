#include "contact.h"
#include "constants.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace millviz {

Propagator oscillator_propagator(double omega0, double zeta, double tau) {
  // Solution operator exp(M tau), M = [[0, 1], [-omega0^2, -2 zeta omega0]], written as
  // e^{-lambda tau} [C I + S (M + lambda I)], lambda = zeta omega0 (standard damped-oscillator algebra).
  Propagator p;
  if (tau <= 0.0) return p;
  const double lambda = zeta * omega0;  // [1/s]
  const double w2 = omega0 * omega0;
  const double b = w2 * (zeta * zeta - 1.0);  // [1/s^2] beta^2, < 0 underdamped
  double EC, ES;                               // e^{-lambda tau} C, e^{-lambda tau} S
  if (std::abs(b) * tau * tau < 1e-10) {
    // near-critical: series of cosh/cos and sinh/sin to second order
    const double E = std::exp(-lambda * tau);
    EC = E * (1.0 + 0.5 * b * tau * tau);
    ES = E * tau * (1.0 + b * tau * tau / 6.0);
  } else if (b < 0.0) {
    const double wd = std::sqrt(-b);  // damped angular frequency
    const double E = std::exp(-lambda * tau);
    EC = E * std::cos(wd * tau);
    ES = E * std::sin(wd * tau) / wd;
  } else {
    // overdamped: separate the two real rates so that nothing overflows for any tau
    const double beta = std::sqrt(b);
    const double r_fast = lambda + beta;  // [1/s]
    const double r_slow = w2 / r_fast;    // product of the rates is omega0^2
    const double e1 = std::exp(-r_slow * tau), e2 = std::exp(-r_fast * tau);
    EC = 0.5 * (e1 + e2);
    ES = (e1 - e2) / (2.0 * beta);
  }
  p.p11 = EC + lambda * ES;
  p.p12 = ES;
  p.p21 = -w2 * ES;
  p.p22 = EC - lambda * ES;
  return p;
}

void WallLaw::init(double k, double g, double m, double step, bool no_attr) {
  kappa = k;
  gamma = g;
  mass = m;
  omega0 = std::sqrt(k / m);
  zeta = g / (2.0 * std::sqrt(k * m));
  no_attraction = no_attr;
  dt = step;
  full = oscillator_propagator(omega0, zeta, dt);
}

namespace {

inline bool in_contact(const WallLaw& L, double s, double w) {
  if (!(s < 0.0)) return false;
  return !L.no_attraction || (-L.kappa * s - L.gamma * w) > 0.0;
}

inline double contact_energy(const WallLaw& L, double s, double w) {
  return 0.5 * L.mass * w * w + (s < 0.0 ? 0.5 * L.kappa * s * s : 0.0);
}

inline void apply(const Propagator& p, double& s, double& w) {
  const double s1 = p.p11 * s + p.p12 * w;
  const double w1 = p.p21 * s + p.p22 * w;
  s = s1;
  w = w1;
}

// Advances (s, w) by the propagator p of the oscillator about its equilibrium s_eq [m].
inline void advance_about(const Propagator& p, double s_eq, double& s, double& w) {
  double u = s - s_eq;
  apply(p, u, w);
  s = u + s_eq;
}

// [s] the first root in (0, t_left] of the free motion s(t) = s + w t + f t^2 / 2, given s >= 0 > s(t_left):
// the quadratic's smaller positive root in the cancellation-free form (q = -(w + sign(w) sqrt(D)) / 2,
// roots s / q and 2 q / f, D = w^2 - 2 f s; Numerical Recipes 3rd ed. Eq. 5.6.4-5.6.5): for w < 0 it is
// s / q = 2 s / (sqrt(D) - w), for w >= 0 (then f < 0) it is 2 q / f = -(w + sqrt(D)) / f. Clamped to
// (0, t_left] against rounding (the root is known to lie there).
double free_entry_time(double s, double w, double f, double t_left) {
  if (f == 0.0) return std::min(s / (-w), t_left);
  const double root_d = std::sqrt(std::max(w * w - 2.0 * f * s, 0.0));  // [m/s]
  const double t = w < 0.0 ? 2.0 * s / (root_d - w) : -(w + root_d) / f;
  return std::min(std::max(t, 0.0), t_left);
}

// A state of the in-contact oscillator, as the propagator from the contact's start gives it at time t.
struct ContactState {
  double t = 0, s = 0, w = 0;  // [s], [m], [m/s]
};

ContactState contact_state_at(const WallLaw& L, double s_eq, double s, double w, double t) {
  ContactState c{t, s, w};
  advance_about(oscillator_propagator(L.omega0, L.zeta, t), s_eq, c.s, c.w);
  return c;
}

// [s] the end within (0, t_left] of a contact that ends inside the interval, with the state there: the root
// of the exit function h, which is < 0 in contact: h = s (the gap closing) or, with no attraction, h = kappa s
// + gamma w (the repulsive force -kappa s - gamma w of Eq. (1) reaching zero; it does so before s does, since
// w >= 0 where s returns to 0). Safeguarded Newton (Numerical Recipes 3rd ed. section 9.4, rtsafe) on the
// exact solution, h' from s' = w, w' = -omega0^2 (s - s_eq) - 2 zeta omega0 w, started from the regula falsi
// point of the interval's ends and kept inside the bracket [lo, hi] (in contact at lo, not at hi); the result
// is the bracket's out-of-contact end within a few ulps of the root. Five to seven propagator evaluations
// where 60 bisections took 60.
ContactState contact_exit(const WallLaw& L, double s_eq, double s, double w, double t_left, const ContactState& at_end) {
  const double a = L.no_attraction ? L.kappa : 1.0, b = L.no_attraction ? L.gamma : 0.0;  // h = a s + b w
  const double w0sq = L.omega0 * L.omega0, two_zw = 2.0 * L.zeta * L.omega0;              // [1/s^2], [1/s]
  auto h_of = [&](const ContactState& c) { return a * c.s + b * c.w; };
  auto dh_of = [&](const ContactState& c) { return a * c.w + b * (-w0sq * (c.s - s_eq) - two_zw * c.w); };
  ContactState lo{0.0, s, w}, hi = at_end;
  const double h0 = h_of(lo), h1 = h_of(hi);
  double t = (h1 > h0) ? t_left * (-h0) / (h1 - h0) : 0.5 * t_left;  // regula falsi start
  for (int it = 0; it < 100 && hi.t - lo.t > 16.0 * std::numeric_limits<double>::epsilon() * hi.t; ++it) {
    if (!(t > lo.t && t < hi.t)) t = 0.5 * (lo.t + hi.t);
    const ContactState c = contact_state_at(L, s_eq, s, w, t);
    (in_contact(L, c.s, c.w) ? lo : hi) = c;
    const double dh = dh_of(c), step = dh != 0.0 ? h_of(c) / dh : 0.0;
    double next = t - step;
    if (!(next > lo.t && next < hi.t) || !std::isfinite(next)) next = 0.5 * (lo.t + hi.t);
    // Newton has converged on one side: probe just past the root so that the bracket closes there.
    if (std::abs(next - t) <= 2.0 * std::numeric_limits<double>::epsilon() * t)
      next = (c.t == lo.t) ? std::min(t * (1.0 + 8.0 * std::numeric_limits<double>::epsilon()), 0.5 * (t + hi.t))
                           : std::max(t * (1.0 - 8.0 * std::numeric_limits<double>::epsilon()), 0.5 * (t + lo.t));
    t = next;
  }
  return hi;
}

}  // namespace

double wall_flow(const WallLaw& L, double tau, double& s, double& w, double f) {
  // In contact: m s'' = -kappa s - gamma s' + m f, i.e. the homogeneous oscillator about the shifted
  // equilibrium s_eq = m f / kappa. Free: s'' = f. Energy E = m w^2/2 + kappa s^2/2 (in contact);
  // dissipated = E0 - E1 + m f (s1 - s0) over each piece.
  double dissipated = 0.0;
  double t_left = tau;
  const double s_eq = L.mass * f / L.kappa;
  bool contact = in_contact(L, s, w);
  for (int event = 0; event < 8 && t_left > 0.0; ++event) {
    if (!contact) {
      // free motion s(t) = s + w t + f t^2 / 2; entry at the first root in (0, t_left] when s >= 0
      const double s_end = s + w * t_left + 0.5 * f * t_left * t_left;
      if (s >= 0.0 && s_end < 0.0) {
        const double hi = free_entry_time(s, w, f, t_left);
        w += f * hi;
        s = 0.0;
        t_left -= hi;
        contact = true;
      } else {
        s = s_end;  // free motion (also: overlapping but released, no_attraction)
        w += f * t_left;
        return dissipated;
      }
    }
    const double e0 = contact_energy(L, s, w), s0 = s;
    const Propagator p = (t_left == L.dt) ? L.full : oscillator_propagator(L.omega0, L.zeta, t_left);
    double s1 = s, w1 = w;
    advance_about(p, s_eq, s1, w1);
    if (in_contact(L, s1, w1)) {
      s = s1;
      w = w1;
      dissipated += e0 - contact_energy(L, s, w) + L.mass * f * (s - s0);
      return dissipated;
    }
    // The contact ends inside the interval: its end from the exact solution.
    const ContactState end = contact_exit(L, s_eq, s, w, t_left, ContactState{t_left, s1, w1});
    const double hi = end.t;
    s = end.s;
    w = end.w;
    if (!L.no_attraction) s = std::max(s, 0.0);
    dissipated += e0 - 0.5 * L.mass * w * w + L.mass * f * (s - s0);  // the spring holds nothing once released
    t_left -= hi;
    contact = false;
  }
  if (t_left > 0.0) {
    s += w * t_left + 0.5 * f * t_left * t_left;
    w += f * t_left;
  }
  return dissipated;
}

namespace {
// One step of the explicit scheme for an isolated in-contact oscillator, on the dimensionless state
// (x, v dt, a dt^2) so that the matrix entries stay of order (omega0 dt)^2 and gamma dt / m (a
// dimensional matrix mixes 1e12 and 1e-21 and ruins the eigenvalues).
Eigen::Matrix3d explicit_step_matrix(double k, double g, double m, double dt) {
  const double W = k / m * dt * dt;  // (omega0 dt)^2
  const double C = g / m * dt;       // gamma dt / m
  Eigen::Matrix3d M;
  for (int c = 0; c < 3; ++c) {
    double x = c == 0, v = c == 1, a = c == 2;
    const double vh = v + 0.5 * a;
    const double x1 = x + vh;
    const double a1 = -W * x1 - C * vh;  // dashpot with the half-step velocity
    const double v1 = vh + 0.5 * a1;
    M(0, c) = x1;
    M(1, c) = v1;
    M(2, c) = a1;
  }
  return M;
}
}  // namespace

double explicit_spectral_radius(double k, double g, double m, double dt) {
  Eigen::EigenSolver<Eigen::Matrix3d> es(explicit_step_matrix(k, g, m, dt), false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

ContactAnalysis analyse_contact(double k, double g, double m, double dt) {
  ContactAnalysis a;
  a.kappa = k;
  a.gamma = g;
  a.m_eff = m;
  a.omega0 = std::sqrt(k / m);
  a.zeta = g / (2.0 * std::sqrt(k * m));
  if (a.zeta < 1.0) {
    const double s = std::sqrt(1.0 - a.zeta * a.zeta);
    a.restitution = std::exp(-a.zeta * kPi / s);  // e = exp(-zeta pi / sqrt(1 - zeta^2))
    a.contact_time = kPi / (a.omega0 * s);      // t_c = pi / omega_d
  } else {
    a.restitution = 0.0;
    a.contact_time = std::numeric_limits<double>::infinity();
  }
  a.omega0_dt = a.omega0 * dt;
  a.gamma_dt_m = g * dt / m;
  // Largest stable dt: grow dt geometrically until the spectral radius exceeds 1, then bisect.
  const double tol = 1e-9;
  double lo = 1e-4 / a.omega0, hi = lo;
  while (explicit_spectral_radius(k, g, m, hi) <= 1.0 + tol && hi < 1e3) {
    lo = hi;
    hi *= 1.25;
  }
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (explicit_spectral_radius(k, g, m, mid) <= 1.0 + tol ? lo : hi) = mid;
  }
  a.explicit_dt_max = lo;
  a.explicit_stable = dt <= lo;
  return a;
}

NumericalCollision numerical_collision(double k, double g, double m, double dt, bool exact, bool no_attraction,
                                       int phases) {
  const double v0 = 1.0;  // [m/s] approach speed; the linear law makes e independent of it
  WallLaw law;
  law.init(k, g, m, dt, no_attraction);
  double e_sum = 0, tc_sum = 0;
  for (int ph = 0; ph < phases; ++ph) {
    const double s0 = v0 * dt * (ph + 0.5) / phases;  // gap at t = 0
    const double t_in = s0 / v0;
    double s = s0, w = -v0, a = 0.0, t_out = -1;
    for (long n = 0; n < 200000; ++n) {
      const double s_prev = s;
      if (exact) {
        wall_flow(law, dt, s, w);
      } else {
        const double wh = w + 0.5 * dt * a;
        s += dt * wh;
        a = (s < 0.0) ? normal_force(k, g, -s, -wh, no_attraction) / m : 0.0;
        w = wh + 0.5 * dt * a;
      }
      if (s_prev < 0.0 && s >= 0.0) {
        t_out = n * dt + dt * (-s_prev) / (s - s_prev);  // linear interpolation of the crossing
        break;
      }
      if (n > 10 && s >= 0.0 && w >= 0.0 && s_prev >= 0.0) break;  // no longer approaching
    }
    e_sum += w / v0;
    tc_sum += t_out >= 0 ? t_out - t_in : std::numeric_limits<double>::infinity();
  }
  return {e_sum / phases, tc_sum / phases};
}

}  // namespace millviz
