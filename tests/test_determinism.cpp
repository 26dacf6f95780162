// Determinism (docs/model.md "Numerical scheme"): same scene, same seed, same binary: bitwise-identical state for 1 and
// 2 threads, and across repeated runs; also an extreme scene in which nothing escapes the vial.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "observers.h"
#include "run_folder.h"
#include "run_writers.h"
#include "simulation.h"
#include "step_loop.h"
#include "test_util.h"

using namespace millviz;

namespace {
struct Result {
  std::vector<double> state;
  std::string impacts;
  double energy_residual;
};

// `threads` until `steps`, and from each (step, count) of `switches` on (ascending steps) that count.
Result run(const Scene& s, int threads, long steps, const std::vector<std::pair<long, int>>& switches = {}) {
  SimOptions o;
  o.threads = threads;
  o.energy_balance = true;
  o.track_ball_contacts = true;
  Simulation sim(s, o);
  ImpactLog log(s.impact_gap_m);
  StepLoop loop;
  loop.add(Trigger::always(), [&](const Simulation& sm) { log.after_step(sm); });
  for (const auto& [at, count] : switches) {
    loop.advance(sim, at);
    sim.set_threads(count);
    EXPECT_EQ(sim.threads(), count);
  }
  loop.advance(sim, steps);
  return {sim.save_state(), impacts_csv(log.impacts(), std::numeric_limits<double>::infinity()), sim.energy().residual_j()};
}

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
}  // namespace

TEST(Determinism, OneAndTwoThreadsAreBitwiseIdentical) {
  // 2000 particles: above the size at which the loops are split over threads
  Scene s = test::scene_from("[charge]\nparticle_count = 2000\n");
  const long steps = 6000;  // 30 ms: the first wall contacts and collisions
  const Result a = run(s, 1, steps), b = run(s, 2, steps), c = run(s, 2, steps);
  EXPECT_TRUE(bitwise_equal(a.state, b.state));
  EXPECT_TRUE(bitwise_equal(b.state, c.state));
  EXPECT_EQ(a.impacts, b.impacts);
  EXPECT_EQ(std::memcmp(&a.energy_residual, &b.energy_residual, sizeof(double)), 0);
}

TEST(Determinism, ThreadCountChangedMidRunIsBitwiseIdentical) {
  // Trajectory::set_threads_before_log: two threads until the proximity log starts, then one. Here 1 -> 2
  // at step 2000 and 2 -> 1 at step 4000 against one thread throughout.
  Scene s = test::scene_from("[charge]\nparticle_count = 2000\n");
  const Result a = run(s, 1, 6000), b = run(s, 1, 6000, {{2000, 2}, {4000, 1}});
  EXPECT_TRUE(bitwise_equal(a.state, b.state));
  EXPECT_EQ(a.impacts, b.impacts);
  EXPECT_EQ(std::memcmp(&a.energy_residual, &b.energy_residual, sizeof(double)), 0);
}

TEST(NoEscape, FortyHertzWithParticlesStartedAgainstOneWall) {
  // nu = 40 Hz (peak vial acceleration 168 g), the array started touching the base at x = -L/2,
  // 20,000 steps. With the soft design contacts (particle-wall 362.2 kg/s^2) the pile pressed by 168 g
  // pushes its bottom layer into the base (measured: centres up to 0.57 mm past the wall plane); the
  // signed-distance wall pushes every body back and none is lost, so the bound is a lost body (centre
  // more than 1 mm, three diameters, outside). The stiff literal wall holds every centre inside.
  struct Case {
    const char* reading;
    double bound_m;
  };
  for (const Case c : {Case{"design", 1e-3}, Case{"literal", 0.0}}) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "[kinematics]\nfrequency_hz = 40.0\n[initial]\nblock_x_min_m = -0.02885\n[contacts]\nreading = \"%s\"\n"
                  "[output]\nenergy_balance = false\n",
                  c.reading);
    Scene s = test::scene_from(buf);
    Simulation sim(s, {});
    const double H = s.half_length_m(), R = s.vial_radius_m;
    double worst = -1;  // largest excursion of a centre beyond a wall [m]
    for (int k = 0; k < 20000; ++k) {
      sim.step();
      if (k % 10 != 9) continue;
      for (int i = 0; i < sim.particle_count(); ++i) {
        ASSERT_TRUE(std::isfinite(sim.x()[i]) && std::isfinite(sim.y()[i]) && std::isfinite(sim.z()[i]));
        worst = std::max({worst, std::abs(sim.x()[i]) - H, std::hypot(sim.y()[i], sim.z()[i]) - R});
      }
      const auto b = sim.ball_position();
      worst = std::max({worst, std::abs(b.x) - H, std::hypot(b.y, b.z) - R});
    }
    std::printf("40 Hz, %s reading, 20000 steps: largest excursion of a centre beyond a wall %.3g m\n", c.reading, worst);
    EXPECT_LE(worst, c.bound_m) << c.reading;
  }
}
