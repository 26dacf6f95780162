// Undamped run in the inertial frame (vial at rest, gamma = 0): velocity Verlet conserves energy with
// an error that falls as dt^2. The observed order is measured from four step sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "simulation.h"
#include "test_util.h"

using namespace millviz;

namespace {
double max_energy_error(double dt, const char* scheme) {
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "%s[charge]\nparticle_count = 60\n[initial]\nlattice_spacing_m = 3.6e-4\nblock_radius_m = 1.2e-3\n"
                "block_x_min_m = -0.027\nball_position_m = [0.0, 0.0, 0.0]\n"
                "[contacts.wall_set]\ngamma_kg_s = 0.0\n[contacts.particle_set]\ngamma_kg_s = 0.0\n"
                "[integration]\ndt_s = %g\nwall_scheme = \"%s\"\n"
                // design reading: every dt of the sweep resolves the powder's wall contacts with the explicit
                // scheme; the literal reading's wall set on a particle needs dt < 0.82 us there (refused above it)
                "[contacts]\nreading = \"design\"\n",
                test::kVialAtRest, dt, scheme);
  Scene s = test::scene_from(buf);
  SimOptions o;
  o.energy_balance = true;
  Simulation sim(s, o);
  // deterministic velocities of about 1 m/s, the ball thrown at the block
  for (int i = 0; i < sim.particle_count(); ++i) {
    const double a = 0.7 * i, b = 1.3 * i;
    sim.set_body(i, {sim.x()[i], sim.y()[i], sim.z()[i]}, {std::cos(a), std::sin(a) * std::cos(b), std::sin(b)});
  }
  sim.set_body(-1, {0.0, 0.0, 0.0}, {-2.0, 0.0, 0.0});
  sim.refresh();
  const long steps = std::lround(0.012 / dt);  // 12 ms: the ball crosses the block, many contacts
  const double e0 = sim.energy().kinetic_j + sim.energy().spring_j;
  double max_err = 0;
  for (long k = 0; k < steps; ++k) {
    sim.step();
    max_err = std::max(max_err, std::abs(sim.energy().kinetic_j + sim.energy().spring_j - e0));
  }
  EXPECT_EQ(sim.energy().work_fictitious_j, 0.0);  // no fictitious force in the inertial frame
  return max_err / e0;
}
}  // namespace

TEST(EnergyConservation, ErrorFallsAsDtSquared) {
  for (const char* scheme : {"explicit", "exact"}) {
    std::vector<double> dts = {4e-6, 2e-6, 1e-6, 5e-7}, err;
    for (double dt : dts) err.push_back(max_energy_error(dt, scheme));
    // least-squares slope of log(err) against log(dt)
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < dts.size(); ++k) {
      const double x = std::log(dts[k]), y = std::log(err[k]);
      sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double n = static_cast<double>(dts.size());
    const double order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    std::printf("%s walls: relative energy error %.3g %.3g %.3g %.3g -> observed order %.2f\n", scheme, err[0], err[1],
                err[2], err[3], order);
    test::report_measurement(std::string("undamped inertial-frame energy error, ") + scheme + " walls, dt 4, 2, 1, 0.5 us",
                             test::g3(err[0]) + " ... " + test::g3(err[3]) + ", order " + test::g3(order));
    EXPECT_NEAR(order, 2.0, 0.3) << scheme;  // second order, +-0.3 for the contact kinks
    EXPECT_LT(err[0], 1e-2) << scheme;
  }
}
