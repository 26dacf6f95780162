// The first ignition (IgnitionEvent, paper Section 1.1) and the seeds (docs/results.md "What a seed does"): the first
// particle is drawn from every particle compressed between ball and base during the first such impact
// after relaxation, and only from those; a seed changes the trajectory, and the same seed repeats it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <set>

#include "observers.h"
#include "reaction.h"
#include "replay.h"
#include "simulation.h"
#include "step_loop.h"
#include "trajectory.h"
#include "test_util.h"

using namespace millviz;

namespace {

// A vial at rest; the ball, 0.2 mm from base- (inside the impact gap), moves slowly onto three particles
// lying on that base, so that it presses them over many steps; particle 3 touches only the ball (on its
// far side) and particle 4 only the base (far from the ball). Particle 0, nearest the axis and pressed
// first, slides outward at 10 m/s (no tangential force holds it) and leaves the press before particle 2,
// the farthest, is reached: no single step has all three compressed.
struct Press {
  Scene scene;
  std::unique_ptr<Simulation> sim;
};
void place_press(const Scene& scene, Simulation& sim);
Press press_scene(double relaxation_periods) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s[charge]\nparticle_count = 5\n[initial]\nball_position_m = [0.0, 0.0, 0.0]\n"
                "[reaction]\nrelaxation_periods = %g\n[output]\nenergy_balance = false\n",
                test::kVialAtRest, relaxation_periods);
  Press p{test::scene_from(buf), nullptr};
  p.sim = std::make_unique<Simulation>(p.scene, SimOptions{1, false, true});
  place_press(p.scene, *p.sim);
  return p;
}

void place_press(const Scene& scene, Simulation& sim) {
  const double H = scene.half_length_m(), r = scene.particle_radius_m(), Rb = scene.ball_radius_m();
  const double xb = -H + Rb + 2.0e-4;  // ball surface 0.2 mm from base- [m]
  sim.set_body(-1, {xb, 0.0, 0.0}, {-0.2, 0.0, 0.0});
  const double xp = -H + r - 1e-6;  // resting on base-, slightly pressed into it
  for (int i = 0; i < 3; ++i) {
    const double a = 2.0943951 * i, rho = 0.5e-3 + 0.4e-3 * i;  // around the contact point, 0.5 to 1.3 mm off the axis:
    const double v_out = i == 0 ? 10.0 : 0.0;  // [m/s] particle 0 slides out of the press
    sim.set_body(i, {xp, rho * std::cos(a), rho * std::sin(a)}, {0, v_out * std::cos(a), v_out * std::sin(a)});  // the ball reaches them one by one
  }
  sim.set_body(3, {xb + Rb + r - 1e-6, 0.0, 0.0}, {-0.2, 0.0, 0.0});  // on the ball's far side
  sim.set_body(4, {xp, 0.0, 0.01}, {0, 0, 0});                          // on the base, 10 mm away (off particle 0's path)
  sim.refresh();
}

}  // namespace

TEST(Ignition, DrawnAmongAllParticlesCompressedDuringTheImpact) {
  Press p = press_scene(0.0);
  ImpactLog impacts(p.scene.impact_gap_m);
  std::vector<std::unique_ptr<OnlineReaction>> seeds;
  for (std::uint64_t seed = 1; seed <= 24; ++seed)
    seeds.push_back(std::make_unique<OnlineReaction>(ReactionParams::from(p.scene), 5, p.scene.particle_radius_m(), seed));
  StepLoop loop;
  long first_compressed = -1, steps_compressed = 0;
  std::size_t at_first = 0, most_at_once = 0;  // compressed at the first compressing step; at any one step
  long first_of[5] = {-1, -1, -1, -1, -1}, last_of[5] = {-1, -1, -1, -1, -1};  // steps each particle was compressed
  loop.add(Trigger::always(), [&](const Simulation& sm) {
    impacts.after_step(sm);
    if (!impacts.compressed_now(0).empty()) {
      if (first_compressed < 0) first_compressed = sm.step_index(), at_first = impacts.compressed_now(0).size();
      ++steps_compressed;
      most_at_once = std::max(most_at_once, impacts.compressed_now(0).size());
      for (int i : impacts.compressed_now(0)) {
        if (first_of[i] < 0) first_of[i] = sm.step_index();
        last_of[i] = sm.step_index();
      }
    }
    for (auto& r : seeds) r->after_step(sm, &impacts);
  });
  loop.advance(*p.sim, std::lround(0.02 / p.scene.dt_s));
  ASSERT_FALSE(impacts.impacts().empty()) << "the ball never left base-";
  const Impact& im = impacts.impacts().front();
  EXPECT_EQ(im.compressed, (std::vector<int>{0, 1, 2})) << "the impact log's compressed set";
  EXPECT_GT(steps_compressed, 5) << "the press should last several steps";
  EXPECT_LT(at_first, 3u) << "the three should be reached at different steps, or this test cannot tell the rule from one "
                             "that draws at the first compressing step";
  EXPECT_LT(most_at_once, 3u) << "no step may have all three compressed, or this test cannot tell the rule from one that draws "
                                 "among those compressed at one step (the last, or the most pressed)";
  EXPECT_LT(last_of[0], first_of[2]) << "particle 0 must leave the press before particle 2 is reached";
  std::set<int> drawn;
  for (auto& r : seeds) {
    ASSERT_TRUE(r->ignited());
    const IgnitionEvent& e = r->first_ignition();
    EXPECT_EQ(e.candidates, 3);
    EXPECT_EQ(e.wall, 0);
    EXPECT_DOUBLE_EQ(e.t_s, im.t_end_s) << "it ignites at the step the impact ends";
    EXPECT_LT(e.particle, 3) << "particle " << e.particle << " was not pressed between ball and base";
    drawn.insert(e.particle);
  }
  EXPECT_EQ(drawn, (std::set<int>{0, 1, 2})) << "each compressed particle is drawn for some seed";
  std::printf("press: compressed from step %ld over %ld steps (particle 0: steps %ld-%ld, particle 2 from %ld; at most %zu at once), "
              "impact ends at %.6g s\n", first_compressed, steps_compressed, first_of[0], last_of[0], first_of[2], most_at_once, im.t_end_s);
}

// The same press recorded as a trajectory and replayed (sim/replay.h): the replay's first ignition draws
// among the same 3 candidates and picks the same particle at the same time as the online reaction, seed
// by seed.
TEST(Ignition, ReplayDrawsAmongTheSameCandidates) {
  const Press ref = press_scene(0.0);
  TrajectoryNeeds needs;
  needs.thresholds_m = {ref.scene.ignition_gap_m};
  needs.t_relax_s = 0;
  Trajectory tr(ref.scene, needs, 1);
  place_press(ref.scene, tr.simulation_before_first_step());
  std::vector<std::unique_ptr<OnlineReaction>> online;
  for (std::uint64_t seed = 1; seed <= 8; ++seed)
    online.push_back(std::make_unique<OnlineReaction>(ReactionParams::from(ref.scene), 5, ref.scene.particle_radius_m(), seed));
  tr.extend(std::lround(0.02 / ref.scene.dt_s), [&](long) {
    for (auto& o : online) o->after_step(tr.simulation(), &tr.impact_log());
  });
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const auto rep = replay_reaction(tr, ReactionParams::from(ref.scene), ref.scene.dt_s, seed);
    const auto on = online[seed - 1]->result();
    ASSERT_TRUE(on.ignited()) << "seed " << seed;
    EXPECT_EQ(on.first.candidates, 3) << "seed " << seed;
    EXPECT_EQ(rep.result.first.candidates, on.first.candidates) << "seed " << seed;
    EXPECT_EQ(rep.result.first.particle, on.first.particle) << "seed " << seed;
    EXPECT_DOUBLE_EQ(rep.result.first.t_s, on.first.t_s) << "seed " << seed;
  }
}

TEST(Ignition, NoneBeforeTheRelaxationTime) {
  // relaxation (0.05 s) after the press has ended: that impact cannot ignite. The run goes on past the
  // relaxation time, to 0.08 s, so that a rule that ignored it would have ignited from the press.
  const double T = 1.0 / 14.6;
  Press p = press_scene(0.05 / T);
  ImpactLog impacts(p.scene.impact_gap_m);
  OnlineReaction r(ReactionParams::from(p.scene), 5, p.scene.particle_radius_m(), 1);
  StepLoop loop;
  loop.add(Trigger::always(), [&](const Simulation& sm) {
    impacts.after_step(sm);
    r.after_step(sm, &impacts);
  });
  loop.advance(*p.sim, std::lround(0.08 / p.scene.dt_s));
  ASSERT_FALSE(impacts.impacts().empty());
  ASSERT_LT(impacts.impacts().front().t_end_s, 0.05) << "the press must end before the relaxation time";
  EXPECT_TRUE(!r.ignited() || r.first_ignition().t_s >= 0.05)
      << "ignited at " << r.first_ignition().t_s << " s, before the relaxation time 0.05 s";
  if (r.ignited()) {
    EXPECT_GT(r.first_ignition().t_s, impacts.impacts().front().t_end_s) << "the press ignited";
  }
}

TEST(Seeds, ChangeTheTrajectoryAndRepeatIt) {
  struct State {
    Vec3 ball;
    std::vector<double> x;
  };
  auto after_relaxation = [](std::uint64_t seed) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "[charge]\nparticle_count = 300\n[integration]\nseed = %llu\n[output]\nenergy_balance = false\n",
                  static_cast<unsigned long long>(seed));
    const Scene s = parse_scene({"seed.toml", std::string("base = \"run01\"\n") + buf});
    Simulation sim(s, SimOptions{});
    StepLoop().advance(sim, std::lround(2.0 * s.period_s() / s.dt_s));
    State st{sim.ball_position(), {}};
    for (int i = 0; i < s.particle_count; ++i) st.x.push_back(sim.x()[i]);
    return st;
  };
  const State a = after_relaxation(1), b = after_relaxation(1), c = after_relaxation(2);
  EXPECT_EQ(std::memcmp(&a.ball, &b.ball, sizeof a.ball), 0) << "the same seed must repeat the trajectory bit for bit";
  EXPECT_EQ(a.x, b.x);
  // the starts differ by at most 1 um per axis (jitter_m); two swings later the particles are far apart
  int moved = 0;
  for (std::size_t i = 0; i < a.x.size(); ++i) moved += std::abs(a.x[i] - c.x[i]) > 3e-4;  // a diameter
  EXPECT_GT(moved, static_cast<int>(a.x.size()) / 2) << "seeds 1 and 2 should give other trajectories after two swings";
  std::printf("after two swings: %d of %zu particles more than a diameter apart in x between seeds 1 and 2; ball %.3g m apart\n",
              moved, a.x.size(), std::hypot(a.ball.x - c.ball.x, a.ball.y - c.ball.y, a.ball.z - c.ball.z));
}
