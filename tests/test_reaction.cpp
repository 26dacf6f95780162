// Reaction model: JMAK kinetics against its closed form and window times; single-particle
// completion for k = 684.5 1/s; a hand-built scenario with known ignition times.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "reaction.h"
#include "replay.h"
#include "trajectory.h"
#include "test_util.h"

using namespace millviz;

TEST(Jmak, ClosedFormAndWindowTimes) {
  for (double k : {0.06845, 6.845, 684.5, 1e5})
    for (double a : {0.05, 0.3, 0.5, 0.7, 0.95}) {
      const double tau = jmak_time(k, 1.649, a);
      EXPECT_NEAR(jmak_alpha(k, 1.649, tau), a, 1e-12) << "k " << k << " a " << a;
      EXPECT_NEAR(tau, std::pow(-std::log(1 - a) / k, 1 / 1.649), 1e-12 * tau);
    }
  EXPECT_EQ(jmak_alpha(684.5, 1.649, -1.0), 0.0);  // not ignited yet
  EXPECT_EQ(jmak_time(684.5, 1.649, 0.0), 0.0);    // alpha_min = 0: the window opens at ignition
  // For k = 0.06845 1/s, tau(0.3) = 2.7 s and tau(0.99) = 12.8 s
  EXPECT_NEAR(jmak_time(0.06845, 1.649, 0.3), 2.7, 0.05);
  EXPECT_NEAR(jmak_time(0.06845, 1.649, 0.99), 12.8, 0.05);
}

TEST(Jmak, SingleParticleCompletesInAbout0_05sAtK684_5) {
  // paper: "reaching completion in about 6e-2 s"; alpha = 0.99 at 0.048 s
  EXPECT_NEAR(jmak_alpha(684.5, 1.649, 0.048), 0.99, 0.001);
  EXPECT_NEAR(jmak_time(684.5, 1.649, 0.99), 0.048, 0.0005);
}

namespace {
// Four particles at rest in a vial at rest, in a row along y: gaps 0.5 mm, 0.5 mm and 0.71 mm.
struct Row {
  Scene scene;
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<OnlineReaction> reaction;
};
Row row_scene(double alpha_min) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s[charge]\nparticle_count = 4\n[initial]\nball_position_m = [0.015, 0.0, 0.0]\n"
                "[reaction]\nalpha_min = %g\nignition_gap_m = 7.0e-4\n[output]\nenergy_balance = false\n",
                test::kVialAtRest, alpha_min);
  Row r{test::scene_from(buf), nullptr, nullptr};
  r.sim = std::make_unique<Simulation>(r.scene, SimOptions{});
  const double d = r.scene.particle_diameter_m;
  const double y[4] = {0.0, d + 5e-4, 2 * (d + 5e-4), 2 * (d + 5e-4) + d + 7.1e-4};
  for (int i = 0; i < 4; ++i) r.sim->set_body(i, {-0.01, y[i], 0.0}, {0, 0, 0});
  r.sim->refresh();
  r.reaction = std::make_unique<OnlineReaction>(ReactionParams::from(r.scene), 4, r.scene.particle_radius_m(), 1);
  return r;
}

// First step s > s0 at which s dt - t_ig >= tau, evaluated exactly as the engine does.
long first_check(double t_ig, double tau, double dt, long s0) {
  long s = s0 + 1;
  while (static_cast<double>(s) * dt - t_ig < tau) ++s;
  return s;
}
}  // namespace

TEST(Propagation, HandBuiltRowHasKnownIgnitionTimes) {
  for (double amin : {0.3, 0.05, 0.0}) {
    Row r = row_scene(amin);
    r.reaction->ignite(0, 0.0);
    const double dt = r.scene.dt_s, k = r.scene.rate_constant_per_s, n = r.scene.avrami_exponent;
    const double tau_open = jmak_time(k, n, amin);
    const long s1 = first_check(0.0, tau_open, dt, 0);
    const long s2 = first_check(s1 * dt, tau_open, dt, s1);
    const long steps = s2 + 20;
    for (long s = 0; s < steps; ++s) {
      r.sim->step();
      r.reaction->after_step(*r.sim, nullptr);
    }
    const auto& t = r.reaction->ignition_times();
    EXPECT_EQ(t[1], s1 * dt) << "alpha_min " << amin;
    EXPECT_EQ(t[2], s2 * dt) << "alpha_min " << amin;
    EXPECT_TRUE(std::isinf(t[3])) << "a 0.71 mm gap is beyond d_ig = 0.7 mm";
    EXPECT_EQ(r.reaction->ignited_count(), 3);
    // a particle ignited at one check ignites others from the next check on, not at the same one
    EXPECT_GT(s2, s1);
  }
}

TEST(Propagation, AlphaCumIsTheMeanOfTheParticles) {
  Row r = row_scene(0.3);
  r.reaction->ignite(2, 0.0);
  const double t = 0.02;
  EXPECT_DOUBLE_EQ(r.reaction->result().alpha_cum(t), jmak_alpha(684.5, 1.649, t) / 4);  // Eq. (3), N_p = 4
}

namespace {
// Two particles at rest in a vial at rest, 5 mm apart (out of range); particle 0 ignited at t = 0. After
// step `move_after`'s check, particle 1 is put 0.5 mm from particle 0 (in range of d_ig = 0.7 mm).
// Returns particle 1's ignition time (+inf: never) after `steps` steps.
double second_ignition(double alpha_min, long move_after, long steps) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s[charge]\nparticle_count = 2\n[initial]\nball_position_m = [0.015, 0.0, 0.0]\n"
                "[reaction]\nalpha_min = %g\nignition_gap_m = 7.0e-4\n[output]\nenergy_balance = false\n",
                test::kVialAtRest, alpha_min);
  const Scene scene = test::scene_from(buf);
  Simulation sim(scene, SimOptions{});
  const double d = scene.particle_diameter_m;
  sim.set_body(0, {-0.01, 0.0, 0.0}, {0, 0, 0});
  sim.set_body(1, {-0.01, d + 5e-3, 0.0}, {0, 0, 0});
  sim.refresh();
  OnlineReaction reaction(ReactionParams::from(scene), 2, scene.particle_radius_m(), 1);
  reaction.ignite(0, 0.0);
  for (long s = 1; s <= steps; ++s) {
    sim.step();
    reaction.after_step(sim, nullptr);
    if (s == move_after) {
      sim.set_body(1, {-0.01, d + 5e-4, 0.0}, {0, 0, 0});
      sim.refresh();
    }
  }
  return reaction.ignition_times()[1];
}
}  // namespace

// Rule 2's closing edge: a particle past alpha = 1 - alpha_min ignites nobody. The last check inside the
// window of a particle ignited at t = 0 is the last step s with s dt <= tau(1 - alpha_min); a neighbour in
// range from that check on ignites there, one in range only from the next check on never does.
TEST(Propagation, WindowClosesAtOneMinusAlphaMin) {
  for (double amin : {0.3, 0.05}) {
    const Scene s = test::scene_from(std::string(test::kVialAtRest) + "[reaction]\nalpha_min = " + std::to_string(amin) + "\n");
    const double dt = s.dt_s, tau_close = jmak_time(s.rate_constant_per_s, s.avrami_exponent, 1 - amin);
    long s_last = 0;
    while (static_cast<double>(s_last + 1) * dt <= tau_close) ++s_last;  // as OnlineReaction: t - t_ig <= tau_close
    std::printf("alpha_min %g: window closes at %.6g s, last check at step %ld\n", amin, tau_close, s_last);
    const double just_before = second_ignition(amin, s_last - 1, s_last + 200);
    EXPECT_EQ(just_before, static_cast<double>(s_last) * dt) << "in range at the last check inside the window";
    const double just_after = second_ignition(amin, s_last, s_last + 200);
    EXPECT_TRUE(std::isinf(just_after)) << "in range only after the window closed, yet ignited at " << just_after;
  }
}

// Where the replay says the mechanics stop (ReplayOutcome::end_step), on a hand-built drop: vial at rest,
// gravity along -x, the ball falling on one layer of 13 particles lying on base- (square lattice of 1.2 mm,
// gaps 0.9 mm inside d_ig = 1 mm). The impact squeezes the centre particle, which ignites first and pushes
// its neighbours apart; two of them come back into range 19-20 ms later, inside its window, and nobody
// else ignites. So the mechanics end at the first step with t > t_ig,last + tau(1 - alpha_min). With
// alpha_min = 0 the window opens at ignition, all 13 ignite within two steps and the end is the last
// ignition (were some left, it would be -1: the window never closes).
TEST(Replay, EndStepIsTheFirstStepAfterTheLastWindowCloses) {
  for (double amin : {0.3, 0.05, 0.0}) {
    char buf[768];
    std::snprintf(buf, sizeof buf,
                  "%sgravity_m_s2 = [-200.0, 0.0, 0.0]\n[charge]\nparticle_count = 13\n"
                  "[initial]\nlattice_spacing_m = 1.2e-3\nblock_radius_m = 2.4e-3\nblock_x_min_m = -0.02885\n"
                  "ball_position_m = [-0.0221, 0.0, 0.0]\n[reaction]\nalpha_min = %g\nrelaxation_periods = 0.0\nignition_gap_m = 3.0e-3\nrate_constant_per_s = 2.0e4\n"
                  "[output]\nenergy_balance = false\nsnapshot_times_s = []\nimpact_gap_m = 1.0e-4\n",
                  test::kVialAtRest, amin);
    const Scene scene = test::scene_from(buf);
    const ReactionParams p = ReactionParams::from(scene);
    TrajectoryNeeds needs;
    needs.thresholds_m = {p.d_ig_m};
    needs.t_relax_s = p.t_relax_s;
    Trajectory tr(scene, needs, 1);
    const double tau_close = jmak_time(p.k_per_s, p.n, 1 - amin);
    tr.extend(std::lround((0.03 + std::min(tau_close, 0.05)) / scene.dt_s));
    const auto rep = replay_reaction(tr, p, scene.dt_s, scene.seed);
    // the first ignition comes at the end of the impact (IgnitionEvent): an impact gap of 0.1 mm lets the
    // rebounding ball end it, where the default 0.3 mm (a diameter) would hold it open on the pile
    ASSERT_TRUE(rep.result.ignited()) << "the ball's impact must compress a particle and end";
    double t_last = 0;
    for (int id : rep.result.order) t_last = std::max(t_last, rep.result.t_ig[id]);
    std::printf("alpha_min %g: %d of 13 ignited, first at %.6g s, last at %.6g s, end_step %ld; (id, t_ig, igniter):", amin,
                rep.result.ignited_count(), rep.result.first.t_s, t_last, rep.end_step);
    for (int id : rep.result.order) std::printf(" (%d, %.6g, %d)", id, rep.result.t_ig[id], rep.result.igniter[id]);
    std::printf("\n");
    if (amin == 0.3) {  // the rule after the last window, with propagation: the last ignition is not the first
      EXPECT_GE(rep.result.ignited_count(), 2);
      EXPECT_LT(rep.result.ignited_count(), 13);
    }
    if (amin == 0.0 && rep.result.ignited_count() < 13) {
      EXPECT_EQ(rep.end_step, -1) << "a window that never closes leaves the end undecided";
      continue;
    }
    long want = 0;
    if (rep.result.ignited_count() == 13) {
      want = std::lround(t_last / scene.dt_s);  // everyone reacts: nothing more needs the mechanics
    } else {
      while (!(static_cast<double>(want) * scene.dt_s > t_last + tau_close)) ++want;
    }
    EXPECT_EQ(rep.end_step, want) << "alpha_min " << amin;
  }
}
