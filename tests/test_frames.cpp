// The same ball integrated in the vial frame (engine, fictitious forces, dt = 5 us) and in the
// inertial frame (RK4 at dt = 0.05 us with walls moving as d(t) + R(t)) agrees over 12 ms, through a
// ball-wall impact; for the paper's motion and for the studies' variants (a sideways translation of the
// fulcrum; the figure-eight of k_alpha = 2 with a quarter-period phase).
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>

#include "kinematics.h"
#include "simulation.h"
#include "test_util.h"

using namespace millviz;

namespace {
struct State {
  Eigen::Vector3d X, V;  // inertial position [m] and velocity [m/s]
};

// Inertial-frame acceleration of the ball: wall contacts evaluated in vial coordinates, rotated back.
Eigen::Vector3d accel(const Scene& s, const VialMotionParams& p, double t, const State& y) {
  const auto f = vial_frame_state(p, t);
  const Eigen::Vector3d rho = f.rotation.transpose() * (y.X - f.fulcrum_position);  // from the fulcrum, vial axes
  const Eigen::Vector3d r = rho - Eigen::Vector3d(0, 0, p.arm_length_m);
  const Eigen::Vector3d v = f.rotation.transpose() * (y.V - f.fulcrum_velocity) - f.omega.cross(rho);  // vial-frame velocity
  const double k = s.pair[0].kappa_kg_s2, g = s.pair[0].gamma_kg_s, M = s.ball_mass_kg, Rb = s.ball_radius_m();
  const double H = s.half_length_m(), R = s.vial_radius_m;
  Eigen::Vector3d fb = Eigen::Vector3d::Zero();
  const double sx = H - std::abs(r.x()) - Rb;
  if (sx < 0) {
    const double sg = r.x() >= 0 ? 1 : -1;
    fb.x() -= sg * normal_force(k, g, -sx, sg * v.x(), false);
  }
  const double rr = std::hypot(r.y(), r.z());
  if (rr > R - Rb) {
    const double ny = r.y() / rr, nz = r.z() / rr;
    const double fn = normal_force(k, g, rr - (R - Rb), v.y() * ny + v.z() * nz, false);
    fb.y() -= fn * ny;
    fb.z() -= fn * nz;
  }
  return f.rotation * fb / M;
}

State rk4(const Scene& s, const VialMotionParams& p, double t, const State& y, double h) {
  auto d = [&](double tt, const State& q) { return State{q.V, accel(s, p, tt, q)}; };
  auto add = [](const State& a, const State& b, double c) { return State{a.X + c * b.X, a.V + c * b.V}; };
  const State k1 = d(t, y), k2 = d(t + h / 2, add(y, k1, h / 2)), k3 = d(t + h / 2, add(y, k2, h / 2)),
              k4 = d(t + h, add(y, k3, h));
  return State{y.X + h / 6 * (k1.X + 2 * k2.X + 2 * k3.X + k4.X), y.V + h / 6 * (k1.V + 2 * k2.V + 2 * k3.V + k4.V)};
}
}  // namespace

TEST(Frames, VialFrameAgreesWithInertialFrame) {
  // The exact wall scheme agrees to 2 um at the paper's dt. The explicit one carries its contact
  // error at 5 us (restitution ~2 % high, `millviz check` column e(dt)), tens of um after one impact;
  // that error is first order in dt (contact entry and exit fall inside a step), 2 um at 0.5 us.
  struct Case {
    const char* scheme;
    double dt, tol;
    const char* motion;  // [kinematics] keys of the variant
  };
  const char* lateral = "lateral_amplitude_m = 0.005\nlateral_phase_rad = 0.3\n";
  const char* eight = "k_alpha = 2.0\nphase_rad = 1.5707963267948966\n";
  for (const Case c : {Case{"exact", 5e-6, 2e-6, ""}, Case{"explicit", 5e-6, 1e-4, ""}, Case{"explicit", 5e-7, 5e-6, ""},
                       Case{"exact", 5e-6, 2e-6, lateral},
                       // alpha at twice the frequency: a larger first-order Coriolis lag (measured 3.8 um), halving with dt
                       Case{"exact", 5e-6, 5e-6, eight}, Case{"exact", 2.5e-6, 2.5e-6, eight}}) {
    const char* scheme = c.scheme;
    SCOPED_TRACE(std::string("motion: ") + (*c.motion ? c.motion : "the paper's"));
    char buf[512];
    std::snprintf(buf, sizeof buf, "[charge]\nparticle_count = 0\n[initial]\nball_position_m = [0.020, 0.004, 0.0]\n"
                  "[integration]\nwall_scheme = \"%s\"\ndt_s = %g\n[kinematics]\n%s", scheme, c.dt, c.motion);
    Scene s = test::scene_from(buf);
    Simulation sim(s, {});
    const auto p = vial_motion_params(s);
    // the ball at rest in the vial frame: inertial velocity d'(0) + R(0) (Omega(0) x rho) (Omega(0) = 0 but
    // for the figure-eight, whose alpha starts at its fastest)
    const auto f0 = vial_frame_state(p, 0.0);
    const Eigen::Vector3d r0(0.020, 0.004, 0.0), rho0 = r0 + Eigen::Vector3d(0, 0, p.arm_length_m);
    State y{inertial_position(p, 0.0, r0), f0.fulcrum_velocity + f0.rotation * f0.omega.cross(rho0)};
    const double h = 5e-8, T = 0.012;
    const long n_ref = std::lround(T / h), per = std::lround(s.dt_s / h);
    double min_gap = 1, max_dev = 0;
    for (long k = 0; k < n_ref; ++k) {
      y = rk4(s, p, k * h, y, h);
      if ((k + 1) % per == 0) {
        sim.step();
        const auto b = sim.ball_position();
        const Eigen::Vector3d X = inertial_position(p, sim.time_s(), Eigen::Vector3d(b.x, b.y, b.z));
        max_dev = std::max(max_dev, (X - y.X).norm());
        min_gap = std::min(min_gap, std::min({sim.ball_wall_gap(0), sim.ball_wall_gap(1), sim.ball_wall_gap(2)}));
      }
    }
    std::printf("%s dt=%g: max |X_vial - X_inertial| = %.3g m over %.0f ms, min ball-wall gap %.3g m\n", scheme, c.dt,
                max_dev, T * 1e3, min_gap);
    test::report_measurement(std::string("ball, vial frame vs inertial frame (RK4 0.05 us) through one impact, ") + scheme +
                                 " walls, dt " + test::g3(c.dt * 1e6) + " us" +
                                 (c.motion == lateral ? ", fulcrum translated sideways (5 mm)" : c.motion == eight ? ", figure-eight (k_alpha 2, phase pi/2)" : ""),
                             test::g3(max_dev * 1e6) + " um over " + test::g3(T * 1e3) + " ms");
    EXPECT_LT(min_gap, 0.0) << "the window must include an impact";
    EXPECT_LT(max_dev, c.tol) << scheme << " dt " << c.dt;
  }
}

namespace {
// A free particle (no contact, no gravity) integrated in the swinging vial frame (fictitious forces,
// dt = 5 us) and mapped to the inertial frame with R(t) moves on a straight line at constant velocity.
// The deviation is the integrator's error in the fictitious forces. It is first order in dt (7.84e-7 m at
// 5 us, 3.92e-7 m at 2.5 us): the step evaluates a(n+1) with v(n+1/2) (sim/simulation.cpp, Simulation::step),
// so the Coriolis term -2 Omega x v lags half a step; with v(n+1) it would be second order.
double free_particle_deviation(double dt, const char* motion = "") {
  char buf[512];
  std::snprintf(buf, sizeof buf, "[charge]\nparticle_count = 1\n[initial]\nball_position_m = [0.012, 0.0, 0.0]\n"
                "[integration]\ndt_s = %g\n[kinematics]\n%s", dt, motion);
  Scene s = test::scene_from(buf);
  Simulation sim(s, {});
  const auto p = vial_motion_params(s);
  const Eigen::Vector3d r0(-0.015, 0.005, 0.0), v0(0.0, 0.05, 0.02);  // vial frame [m], [m/s]
  sim.set_body(0, {r0.x(), r0.y(), r0.z()}, {v0.x(), v0.y(), v0.z()});
  sim.refresh();
  // inertial velocity V = R (v + Omega x rho), rho = L e_z + r (Omega in vial axes)
  const auto f0 = vial_frame_state(p, 0.0);
  const Eigen::Vector3d rho0 = r0 + Eigen::Vector3d(0, 0, p.arm_length_m);
  const Eigen::Vector3d X0 = inertial_position(p, 0.0, r0), V0 = f0.fulcrum_velocity + f0.rotation * (v0 + f0.omega.cross(rho0));
  const double T = 0.012;
  const long steps = std::lround(T / s.dt_s);
  double max_dev = 0, min_gap = 1, path = 0;
  for (long k = 0; k < steps; ++k) {
    sim.step();
    const double t = sim.time_s();
    const Eigen::Vector3d r(sim.x()[0], sim.y()[0], sim.z()[0]);
    const Eigen::Vector3d X = inertial_position(p, t, r);
    max_dev = std::max(max_dev, (X - (X0 + V0 * t)).norm());
    min_gap = std::min({min_gap, sim.particle_wall_gap(0, 0), sim.particle_wall_gap(0, 1), sim.particle_wall_gap(0, 2)});
    const auto b = sim.ball_position();
    min_gap = std::min(min_gap, (r - Eigen::Vector3d(b.x, b.y, b.z)).norm() - s.ball_radius_m() - s.particle_radius_m());
    path = std::max(path, (r - r0).norm());
  }
  std::printf("free particle, dt = %g s: max |X - (X0 + V0 t)| = %.3g m over %.0f ms; it moved %.3g m in the vial "
              "frame; min gap to walls and ball %.3g m\n", dt, max_dev, T * 1e3, path, min_gap);
  EXPECT_GT(min_gap, 0.0) << "the particle must stay free of contacts";
  EXPECT_GT(path, 1e-3) << "the vial must move under it";
  return max_dev;
}
}  // namespace

TEST(Frames, FreeParticleIsAStraightUniformLineInTheInertialFrame) {
  const double e5 = free_particle_deviation(5e-6), e25 = free_particle_deviation(2.5e-6);
  EXPECT_LT(e5, 2e-6);  // measured 7.8e-7 m over 12 ms (14 mm of travel in the vial frame)
  EXPECT_GT(e5 / e25, 1.8) << "the error must fall at least in proportion to dt (measured ratio 2.0)";
  // the studies' motion variants (a wrong sign or a missing term of -R^T d'' is off by millimetres and does
  // not shrink with dt): the sideways translation within the same bound (measured 7.6e-7 m); the figure-eight,
  // whose alpha runs at twice the frequency and so has a larger Coriolis lag, within 5e-6 m (measured 2.6e-6 m)
  // and first order in dt like the paper's motion
  EXPECT_LT(free_particle_deviation(5e-6, "lateral_amplitude_m = 0.005\nlateral_phase_rad = 0.3\n"), 2e-6);
  const char* eight = "k_alpha = 2.0\nphase_rad = 1.5707963267948966\n";
  const double f5 = free_particle_deviation(5e-6, eight), f25 = free_particle_deviation(2.5e-6, eight);
  EXPECT_LT(f5, 5e-6);
  EXPECT_GT(f5 / f25, 1.8) << "the figure-eight's error must fall at least in proportion to dt";
}
