// One binary collision per pair class, run through the engine: the rebound gives the analytic
// restitution within 1 % and the analytic contact time within 2 % (vial at rest, dt = 0.1 us so that
// the step resolves the 100-140 us contact to 0.1 %). Plus the exact propagator against closed forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "contact.h"
#include "simulation.h"
#include "test_util.h"

using namespace millviz;

namespace {

struct Outcome {
  double restitution = 0, contact_time_s = 0;
};

// Scene with the vial at rest, `n` particles, the given dt, wall scheme and contact reading.
Scene collision_scene(int n, const char* scheme, double dt, const char* reading = "design") {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s[charge]\nparticle_count = %d\n[integration]\ndt_s = %g\nwall_scheme = \"%s\"\n"
                "[contacts]\nreading = \"%s\"\n[output]\nenergy_balance = false\n",
                test::kVialAtRest, n, dt, scheme, reading);
  return test::scene_from(buf);
}

// Runs until the bodies have separated; `gap` gives the surface gap (< 0 in contact) and
// `approach` the approach speed along the normal (> 0 closing).
template <class Gap, class Approach>
Outcome run_collision(Simulation& sim, Gap gap, Approach approach) {
  const double v0 = approach();
  const double dt = sim.scene().dt_s;
  long in_contact = 0;
  bool touched = false;
  for (long k = 0; k < 2000000; ++k) {
    sim.step();
    if (gap() < 0) {
      ++in_contact;
      touched = true;
    } else if (touched) {
      break;
    }
  }
  // a few more steps so that no force acts any more
  for (int k = 0; k < 10; ++k) sim.step();
  return {-approach() / v0, in_contact * dt};
}

void expect_matches_analytic(const Outcome& o, PairClass c, const Scene& s, const char* what) {
  const auto a = analyse_contact(s.pair[int(c)].kappa_kg_s2, s.pair[int(c)].gamma_kg_s, s.effective_mass_kg(c), s.dt_s);
  EXPECT_NEAR(o.restitution, a.restitution, 0.01 * a.restitution) << what;
  EXPECT_NEAR(o.contact_time_s, a.contact_time, 0.02 * a.contact_time) << what;
}

}  // namespace

TEST(BinaryCollision, ParticleParticle) {
  Scene s = collision_scene(2, "exact", 1e-7);
  Simulation sim(s, {});
  const double r = s.particle_radius_m();
  sim.set_body(0, {-0.01 - 2 * r, 0.01, 0}, {0.5, 0, 0});
  sim.set_body(1, {-0.01 + 2 * r, 0.01, 0}, {-0.5, 0, 0});
  sim.refresh();
  auto gap = [&] { return std::abs(sim.x()[1] - sim.x()[0]) - 2 * r; };
  auto approach = [&] { return sim.vx()[0] - sim.vx()[1]; };
  expect_matches_analytic(run_collision(sim, gap, approach), PairClass::ParticleParticle, s, "particle-particle");
}

TEST(BinaryCollision, ParticleBall) {
  Scene s = collision_scene(1, "exact", 1e-7);
  Simulation sim(s, {});
  const double r = s.particle_radius_m(), Rb = s.ball_radius_m();
  sim.set_body(-1, {0.0, 0, 0}, {0, 0, 0});
  sim.set_body(0, {-(Rb + r + 1e-4), 0, 0}, {1.0, 0, 0});
  sim.refresh();
  auto gap = [&] { return std::abs(sim.ball_position().x - sim.x()[0]) - r - Rb; };
  auto approach = [&] { return sim.vx()[0] - sim.ball_velocity().x; };
  expect_matches_analytic(run_collision(sim, gap, approach), PairClass::ParticleBall, s, "particle-ball");
}

// Design reading: the powder's walls use the particle set, underdamped (e = 0.5, t_c = 100 us).
TEST(BinaryCollision, ParticleWallBothSchemes) {
  for (const char* scheme : {"exact", "explicit"}) {
    Scene s = collision_scene(1, scheme, 1e-7, "design");
    Simulation sim(s, {});
    const double r = s.particle_radius_m(), H = s.half_length_m();
    sim.set_body(0, {H - r - 1e-4, 0.01, 0}, {1.0, 0, 0});
    sim.refresh();
    auto gap = [&] { return sim.particle_wall_gap(0, 1); };
    auto approach = [&] { return sim.vx()[0]; };
    expect_matches_analytic(run_collision(sim, gap, approach), PairClass::ParticleWall, s, scheme);
  }
}

// The ball-wall class uses the wall set in both readings. With no particles, the literal reading's
// stiff particle-wall class cannot occur, so the explicit scheme is not refused for it.
TEST(BinaryCollision, BallWallBothSchemes) {
  for (const char* reading : {"design", "literal"})
  for (const char* scheme : {"exact", "explicit"}) {
    SCOPED_TRACE(std::string(reading) + " reading");
    Scene s = collision_scene(0, scheme, 1e-7, reading);
    Simulation sim(s, {});
    const double Rb = s.ball_radius_m(), H = s.half_length_m();
    sim.set_body(-1, {-H + Rb + 1e-4, 0, 0}, {-1.0, 0, 0});
    sim.refresh();
    auto gap = [&] { return sim.ball_wall_gap(0); };
    auto approach = [&] { return -sim.ball_velocity().x; };
    expect_matches_analytic(run_collision(sim, gap, approach), PairClass::BallWall, s, scheme);
  }
}

// Literal reading: the wall set on a 0.7 mg particle is overdamped (zeta = gamma / (2 sqrt(kappa m)),
// about 16), so the particle does not rebound (analytic e = 0) but comes to rest against the wall. The
// damping alone stops it within m v0 / gamma (m dv/dt <= -gamma v while in contact): that bounds its
// penetration (at 0.1 us the sampled peak is within 1 % of the bound; at 5 us the gap is sampled at step
// ends only, so there it bounds the step-end penetrations). Exact wall scheme at 0.1 us and at the paper's
// 5 us (the explicit one is refused there).
TEST(BinaryCollision, LiteralParticleWallIsOverdampedAndDoesNotRebound) {
  for (double dt : {1e-7, 5e-6}) {
    SCOPED_TRACE("dt = " + std::to_string(dt));
    Scene s = collision_scene(1, "exact", dt, "literal");
    const auto& set = s.pair[int(PairClass::ParticleWall)];
    const double m = s.effective_mass_kg(PairClass::ParticleWall);
    const auto a = analyse_contact(set.kappa_kg_s2, set.gamma_kg_s, m, dt);
    EXPECT_GT(a.zeta, 10.0);
    EXPECT_EQ(a.restitution, 0.0);
    Simulation sim(s, {});
    const double r = s.particle_radius_m(), H = s.half_length_m(), v0 = 1.0;
    sim.set_body(0, {H - r - 1e-4, 0.01, 0}, {v0, 0, 0});
    sim.refresh();
    double min_gap = 1.0;
    const long steps = std::lround(2e-3 / dt);  // 0.1 ms of flight, then 1.9 ms at the wall
    for (long k = 0; k < steps; ++k) {
      sim.step();
      min_gap = std::min(min_gap, sim.particle_wall_gap(0, 1));
    }
    std::printf("literal particle-wall, dt = %g s: min gap %.3g m (bound -%.3g m), speed after 2 ms %.3g m/s\n", dt,
                min_gap, m * v0 / set.gamma_kg_s, std::abs(sim.vx()[0]));
    EXPECT_LT(min_gap, 0.0);                             // it reached the wall
    EXPECT_GE(min_gap, -m * v0 / set.gamma_kg_s);        // and was stopped by the damping within its bound
    EXPECT_LT(std::abs(sim.vx()[0]), 1e-6 * v0);         // no rebound: at rest against the wall
  }
}

TEST(BinaryCollision, ExactWallSchemeIsExactAtThePaperStep) {
  // The exact scheme resolves entry and exit inside the step, so dt = 5 us changes nothing.
  const auto a = analyse_contact(362.2, 4.85e-3, 7e-7, 5e-6);
  const auto n = numerical_collision(362.2, 4.85e-3, 7e-7, 5e-6, true, false);
  EXPECT_NEAR(n.restitution, a.restitution, 1e-9);
  // the contact time is measured from the step-end gaps by linear interpolation of the exit crossing,
  // which is exact only to O(dt^2) of the curvature of s(t) there: 1e-4 of t_c
  EXPECT_NEAR(n.contact_time, a.contact_time, 1e-4 * a.contact_time);
}

TEST(Propagator, MatchesClosedFormsInAllRegimes) {
  // x'' + 2 zeta w x' + w^2 x = 0, x(0) = 1, x'(0) = 0, closed forms at t.
  const double w = 1000.0, t = 1.7e-3;
  for (double zeta : {0.2, 1.0, 3.0, 16.3}) {
    const auto p = oscillator_propagator(w, zeta, t);
    double x;
    if (zeta < 1) {
      const double wd = w * std::sqrt(1 - zeta * zeta);
      x = std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta * w / wd * std::sin(wd * t));
    } else if (zeta == 1) {
      x = std::exp(-w * t) * (1 + w * t);
    } else {
      const double b = w * std::sqrt(zeta * zeta - 1), l1 = -zeta * w + b, l2 = -zeta * w - b;
      x = (l1 * std::exp(l2 * t) - l2 * std::exp(l1 * t)) / (l1 - l2);
    }
    EXPECT_NEAR(p.p11, x, 1e-9) << "zeta " << zeta;
    // composition: two half steps equal one step
    const auto h = oscillator_propagator(w, zeta, t / 2);
    EXPECT_NEAR(h.p11 * h.p11 + h.p12 * h.p21, p.p11, 1e-9) << "zeta " << zeta;
  }
}

TEST(Stability, UndampedExplicitLimitIsTwoOverOmega) {
  const auto a = analyse_contact(362.2, 0.0, 3.5e-7, 5e-6);
  EXPECT_NEAR(a.explicit_dt_max * a.omega0, 2.0, 1e-3);
}

TEST(Stability, LiteralParticleWallNeedsTensOfNanoseconds) {
  // The literal particle-wall contact is stable only below ~25-50 ns.
  const auto a = analyse_contact(4.14e6, 55.452, 7e-7, 5e-6);
  EXPECT_GT(a.zeta, 16.0);
  EXPECT_FALSE(a.explicit_stable);
  EXPECT_GT(a.explicit_dt_max, 2.0e-8);
  EXPECT_LT(a.explicit_dt_max, 5.0e-8);
}

namespace {
// An independent oracle for the exact wall flow: the same events (free flight under f, entry at s = 0, the
// forced damped oscillator in contact, its end where the gap closes or, with no attraction, where the force
// -kappa s - gamma w reaches zero), each event located by 200 bisections on the closed forms.
struct OracleState {
  double s, w;
};
bool oracle_in_contact(const WallLaw& L, double s, double w) {
  return s < 0.0 && (!L.no_attraction || -L.kappa * s - L.gamma * w > 0.0);
}
OracleState oracle_contact_at(const WallLaw& L, double s_eq, OracleState c, double t) {
  const Propagator p = oscillator_propagator(L.omega0, L.zeta, t);
  const double u = c.s - s_eq;
  return {p.p11 * u + p.p12 * c.w + s_eq, p.p21 * u + p.p22 * c.w};
}
OracleState oracle_flow(const WallLaw& L, double tau, OracleState c, double f) {
  const double s_eq = L.mass * f / L.kappa;
  bool contact = oracle_in_contact(L, c.s, c.w);
  for (int event = 0; event < 8 && tau > 0.0; ++event) {
    if (!contact) {
      auto free_s = [&](double t) { return c.s + c.w * t + 0.5 * f * t * t; };
      if (!(c.s >= 0.0 && free_s(tau) < 0.0)) return {free_s(tau), c.w + f * tau};
      double lo = 0, hi = tau;
      for (int k = 0; k < 200; ++k) (free_s(0.5 * (lo + hi)) >= 0.0 ? lo : hi) = 0.5 * (lo + hi);
      c = {0.0, c.w + f * hi};
      tau -= hi;
      contact = true;
      continue;
    }
    const OracleState end = oracle_contact_at(L, s_eq, c, tau);
    if (oracle_in_contact(L, end.s, end.w)) return end;
    double lo = 0, hi = tau;
    for (int k = 0; k < 200; ++k) {
      const OracleState m = oracle_contact_at(L, s_eq, c, 0.5 * (lo + hi));
      (oracle_in_contact(L, m.s, m.w) ? lo : hi) = 0.5 * (lo + hi);
    }
    c = oracle_contact_at(L, s_eq, c, hi);
    if (!L.no_attraction) c.s = std::max(c.s, 0.0);
    tau -= hi;
    contact = false;
  }
  return {c.s + c.w * tau + 0.5 * f * tau * tau, c.w + f * tau};
}
}  // namespace

// The wall flow's closed-form entry and Newton-located exit against the bisection oracle: states drawn over
// approach, release and pressed contacts (entry from free flight, exits in both contact-end readings,
// forcing towards and away from the wall), for the design (underdamped) and literal (overdamped, zeta 16)
// particle-wall sets and the ball-wall set, at the paper's 5 us step: speeds from 2 mm/s to 2 km/s and
// forcing up to 6e7 m/s^2 (beyond a particle pressed between ball and wall), log-uniform. The end states agree to
// 1e-9 of the step's scale (a root located at the wrong event, or on the wrong function, is off by far more).
TEST(WallFlow, EntriesAndExitsMatchABisectionOracle) {
  struct Set {
    double kappa, gamma, mass;
  };
  const Set sets[] = {{362.2, 4.85e-3, 7e-7}, {4.14e6, 55.452, 7e-7}, {1.0e6, 1.0, 8.4e-3}};
  const double dt = 5e-6;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int exits = 0, entries = 0;
  for (const Set& set : sets)
    for (bool no_attr : {false, true}) {
      WallLaw L;
      L.init(set.kappa, set.gamma, set.mass, dt, no_attr);
      for (int k = 0; k < 20000; ++k) {
        const double v = 2.0 * u(rng) * std::pow(10.0, 3.0 * u(rng));                    // [m/s]
        const double s = (std::abs(v) + 1e-3) * dt * (0.5 * u(rng) + u(rng));         // [m] a gap or overlap of the step's scale
        const double f = 2000.0 * u(rng) * std::pow(10.0, 3.0 * (u(rng) + 0.5));                 // [m/s^2] the other forces' normal part
        double s1 = s, w1 = v;
        wall_flow(L, dt, s1, w1, f);
        const OracleState o = oracle_flow(L, dt, {s, v}, f);
        const double scale_s = std::abs(v) * dt + std::abs(s) + std::abs(f) * dt * dt + 1e-12, scale_w = std::abs(v) + std::abs(f) * dt + 1e-9;
        ASSERT_NEAR(s1, o.s, 1e-9 * scale_s) << "kappa " << set.kappa << " no_attr " << no_attr << " s " << s << " v " << v << " f " << f;
        ASSERT_NEAR(w1, o.w, 1e-9 * scale_w) << "kappa " << set.kappa << " no_attr " << no_attr << " s " << s << " v " << v << " f " << f;
        const bool was_in = oracle_in_contact(L, s, v);
        exits += was_in && !oracle_in_contact(L, o.s, o.w);
        entries += !was_in && s >= 0 && o.s < 0;
      }
    }
  EXPECT_GT(exits, 500);  // the draw exercises both events
  EXPECT_GT(entries, 500);
}
