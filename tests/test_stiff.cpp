// The literal contact reading (particle-wall kappa = 4.14e6 kg/s^2, gamma = 55.452 kg/s on a 0.7 mg
// particle: zeta = 16.3, omega0 dt = 12.2 at 5 us) runs stably at 5 us with the exact wall scheme,
// and a particle pressed onto a base by the vial acceleration follows a 5 ns explicit reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "simulation.h"
#include "test_util.h"

using namespace millviz;

namespace {
Scene literal(int n, const char* scheme, double dt) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "[charge]\nparticle_count = %d\n[contacts]\nreading = \"literal\"\n"
                "[integration]\nwall_scheme = \"%s\"\ndt_s = %g\n",
                n, scheme, dt);
  return test::scene_from(buf);
}
}  // namespace

TEST(Stiff, ExplicitLiteralReadingIsRefusedWithTheStableDt) {
  try {
    require_stable(literal(10, "explicit", 5e-6));
    FAIL() << "explicit literal reading at 5 us must be refused";
  } catch (const UnstableSchemeError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("particle-wall"), std::string::npos) << m;
    EXPECT_NE(m.find("largest stable dt = 2.52"), std::string::npos) << m;
  }
}

TEST(Stiff, PressedParticleMatchesFiveNanosecondExplicitReference) {
  // t = 0 is an inversion point: the vial pushes bodies towards +x (a_x = L theta0 w^2 cos(alpha0))
  // for a quarter swing (17 ms), then the particle lifts off and flies. The window covers both.
  const double T = 0.022;
  Scene se = literal(1, "exact", 5e-6), sr = literal(1, "explicit", 5e-9);
  Simulation ex(se, {}), ref(sr, {});
  const double H = se.half_length_m(), r = se.particle_radius_m();
  for (Simulation* s : {&ex, &ref}) {
    s->set_body(0, {H - r, 0.014, 0.0}, {0, 0, 0});
    s->refresh();
  }
  const long per = std::lround(se.dt_s / sr.dt_s);
  double max_pen = 0, max_dpen = 0, max_dx = 0, max_dv = 0;
  bool lifted = false;
  const long n = std::lround(T / se.dt_s);
  for (long k = 0; k < n; ++k) {
    ex.step();
    for (long j = 0; j < per; ++j) ref.step();
    const double pe = -std::min(ex.particle_wall_gap(0, 1), 0.0), pr = -std::min(ref.particle_wall_gap(0, 1), 0.0);
    max_pen = std::max(max_pen, pr);
    max_dpen = std::max(max_dpen, std::abs(pe - pr));
    max_dx = std::max(max_dx, std::abs(ex.x()[0] - ref.x()[0]));
    max_dv = std::max(max_dv, std::abs(ex.vx()[0] - ref.vx()[0]));
    lifted |= ref.particle_wall_gap(0, 1) > 1e-4;
  }
  std::printf("pressed particle: max penetration %.3g m, max |delta_exact - delta_ref| %.3g m, max |dx| %.3g m, "
              "max |dvx| %.3g m/s, final x %.6g vs %.6g m\n",
              max_pen, max_dpen, max_dx, max_dv, ex.x()[0], ref.x()[0]);
  test::report_measurement("literal reading, particle pressed on a base then lifting off, 5 us exact vs 5 ns explicit",
                           "penetration " + test::g3(max_pen) + " m, differs by " + test::g3(max_dpen) + " m; position " + test::g3(max_dx) +
                               " m; velocity " + test::g3(max_dv) + " m/s");
  EXPECT_TRUE(lifted) << "the window must include the lift-off";
  EXPECT_GT(max_pen, 1e-11);
  // Tolerances (measured: 0.02 % of the peak, 6e-8 m, 3.4e-5 m/s): the penetration, quasi-static at
  // m a / kappa ~ 3e-11 m, within 1 % of its peak; the position within 0.5 um over the 22 ms path (it
  // is set by the lift-off, resolved to the 5 us step); the velocity within 2e-4 m/s, a tenth of what
  // one step of the vial acceleration (220 m/s^2 x 5 us = 1.1e-3 m/s) would give.
  EXPECT_LT(max_dpen, 0.01 * max_pen);
  EXPECT_LT(max_dx, 5e-7);
  EXPECT_LT(max_dv, 2e-4);
}

TEST(Stiff, LiteralReadingRunsStablyAtFiveMicroseconds) {
  Scene s = literal(1000, "exact", 5e-6);
  Simulation sim(s, {});
  for (int k = 0; k < 12000; ++k) sim.step();  // 60 ms: first contacts with both bases
  const double H = s.half_length_m(), R = s.vial_radius_m;
  for (int i = 0; i < sim.particle_count(); ++i) {
    ASSERT_TRUE(std::isfinite(sim.x()[i]) && std::isfinite(sim.vx()[i]));
    ASSERT_LE(std::abs(sim.x()[i]), H);
    ASSERT_LE(std::hypot(sim.y()[i], sim.z()[i]), R);
  }
  // the stiff wall holds the powder: overlaps stay far below a diameter
  EXPECT_LT(sim.max_overlap_ratio()[int(PairClass::ParticleWall)], 0.01);
  test::report_measurement("literal reading, 1000 particles, 60 ms at 5 us: largest particle-wall overlap",
                           test::g3(sim.max_overlap_ratio()[int(PairClass::ParticleWall)]) + " diameters");
}
