// The engine's parts on their own: the JMAK header (included first: it must need nothing else), the
// cell grid against a brute-force O(N^2) search, the skin monitor's rebuild rule, and the initial state
// against what a fresh simulation reports by id.
#include "jmak.h"
#include "initial_state.h"
#include "cell_grid.h"
#include "skin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "observers.h"
#include "simulation.h"
#include "stats.h"
#include "test_util.h"

using namespace millviz;

namespace {

struct Points {
  std::vector<double> x, y, z;
};

// Uniform points in [-h, h]^3, some of them beyond the grid's box (edge cells must take them).
Points random_points(int n, double h, unsigned seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-h, h);
  Points p;
  for (int i = 0; i < n; ++i) p.x.push_back(u(g)), p.y.push_back(u(g)), p.z.push_back(u(g));
  return p;
}

std::vector<int> brute_force(const Points& p, int i, double cut, bool strict) {
  std::vector<int> out;
  for (int j = 0; j < static_cast<int>(p.x.size()); ++j) {
    const double ex = p.x[i] - p.x[j], ey = p.y[i] - p.y[j], ez = p.z[i] - p.z[j];
    const double d2 = ex * ex + ey * ey + ez * ez;
    if (j != i && (strict ? d2 < cut * cut : d2 <= cut * cut)) out.push_back(j);
  }
  return out;
}

}  // namespace

TEST(Jmak, Equation2AndItsInverseInClosedForm) {
  const double k = 684.5, n = 1.649, tau = 0.01;
  EXPECT_EQ(jmak_alpha(k, n, tau), 1.0 - std::exp(-k * std::pow(tau, n)));  // the same expression, bit for bit
  EXPECT_EQ(jmak_time(k, n, 0.5), std::pow(-std::log1p(-0.5) / k, 1.0 / n));
  EXPECT_EQ(jmak_alpha(k, n, 0.0), 0.0);
}

TEST(CellGrid, OctantQueryFindsEveryPairOfTheBruteForceSearch) {
  // The engine's use: cells of twice the cutoff, the 2x2x2 cells of a body's octant.
  const double cut = 1e-3, cell = 2 * cut, h = 0.01;
  const int cells = static_cast<int>(std::ceil(2 * (h + cell) / cell)) + 1;  // one cell beyond, as the engine has it
  CellGrid grid({-h - cell, -h - cell, -h - cell}, cell, {cells, cells, cells});
  const Points p = random_points(3000, h + 1.5 * cell, 7);  // some beyond the grid's lower faces
  std::vector<int> cell_of(p.x.size()), octant(p.x.size());
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    const auto pl = grid.place(p.x[i], p.y[i], p.z[i]);
    cell_of[i] = pl.cell, octant[i] = pl.octant;
  }
  grid.sort(cell_of);
  long pairs = 0;
  for (int i = 0; i < static_cast<int>(p.x.size()); ++i) {
    std::vector<int> got;
    grid.for_each_range_in_octant(octant[i], [&](int k0, int k1) {
      for (int k = k0; k < k1; ++k) {
        const int j = grid.order()[k];
        const double ex = p.x[i] - p.x[j], ey = p.y[i] - p.y[j], ez = p.z[i] - p.z[j];
        if (j != i && ex * ex + ey * ey + ez * ez < cut * cut) got.push_back(j);
      }
    });
    std::sort(got.begin(), got.end());
    const std::vector<int> want = brute_force(p, i, cut, true);
    ASSERT_EQ(got, want) << "body " << i;
    pairs += static_cast<long>(want.size());
  }
  EXPECT_GT(pairs, 1000);  // the test sees many pairs, not an empty space
}

TEST(CellGrid, NearQueryOfACoveringGridFindsEveryPairOfTheBruteForceSearch) {
  // The proximity log's and the reaction's use: cells of at least the reach, the 3x3x3 cells around.
  const double reach = 1.1e-3, h = 0.008;
  const CellGrid grid = CellGrid::covering({-h, -h, -h}, {h, h, h}, reach, 100000);
  EXPECT_GE(grid.cell_m(), reach);
  const Points p = random_points(2500, 1.3 * h, 11);
  std::vector<int> cell_of(p.x.size());
  for (std::size_t i = 0; i < p.x.size(); ++i) cell_of[i] = grid.cell_at(p.x[i], p.y[i], p.z[i]);
  CellGrid g = grid;
  g.sort(cell_of);
  for (int i = 0; i < static_cast<int>(p.x.size()); ++i) {
    std::vector<int> got;
    g.for_each_near(cell_of[i], [&](int j) {
      const double ex = p.x[i] - p.x[j], ey = p.y[i] - p.y[j], ez = p.z[i] - p.z[j];
      if (j != i && ex * ex + ey * ey + ez * ez <= reach * reach) got.push_back(j);
    });
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, brute_force(p, i, reach, false)) << "body " << i;
  }
}

TEST(CellGrid, CoveringGridStaysWithinItsCellBudget) {
  const CellGrid g = CellGrid::covering({-1, -1, -1}, {1, 1, 1}, 1e-4, 5000);  // 2e4^3 cells of the reach
  EXPECT_LE(g.cell_count(), 5000);
  EXPECT_GE(g.cell_m(), 1e-4);
}

TEST(CellGrid, SortKeepsAscendingIndicesWithinACellAndLeavesOutNegativeCells) {
  CellGrid g({0, 0, 0}, 1.0, {2, 1, 1});
  g.sort({1, 0, -1, 1, 0, -1});
  EXPECT_EQ(g.order(), (std::vector<int>{1, 4, 0, 3}));
  std::vector<int> seen;
  g.for_each_near(0, [&](int j) { seen.push_back(j); });
  EXPECT_EQ(seen, (std::vector<int>{1, 4, 0, 3}));
}

TEST(SkinMonitor, KeepsTheTwoLargestAsASortedScanWould) {
  // Random squared displacements with many ties (a few distinct values, some zero): after every add the
  // monitor holds the largest and second largest of all values so far (a tie counting twice).
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> pick(0, 6);
  for (int run = 0; run < 200; ++run) {
    SkinMonitor m;
    std::vector<double> seen;
    for (int k = 0; k < 40; ++k) {
      const double d = pick(rng) * 1e-9;
      m.add(d);
      seen.push_back(d);
      std::vector<double> s = seen;
      std::sort(s.rbegin(), s.rend());
      ASSERT_EQ(m.largest_m2, s[0]) << "run " << run << " add " << k;
      ASSERT_EQ(m.second_m2, s.size() > 1 ? s[1] : 0.0) << "run " << run << " add " << k;
    }
  }
}

TEST(SkinMonitor, RebuildWhenTheTwoLargestDisplacementsTogetherExceedTheSkin) {
  const double skin = 4e-4;
  {
    SkinMonitor m;  // one body alone may move up to the whole skin: nothing can have come closer than that
    m.add(std::pow(0.99 * skin, 2));
    EXPECT_FALSE(m.exceeded(skin));
    m.add(std::pow(1.01 * skin, 2));
    EXPECT_TRUE(m.exceeded(skin));
  }
  {
    SkinMonitor m;  // two bodies moving towards each other: each may move half the skin
    m.add(std::pow(0.499 * skin, 2));
    m.add(std::pow(0.499 * skin, 2));
    EXPECT_FALSE(m.exceeded(skin));
    m.add(std::pow(0.502 * skin, 2));  // the two largest are now 0.502 and 0.499 of the skin
    EXPECT_TRUE(m.exceeded(skin));
  }
  {
    SkinMonitor a, b, all;  // merging per-block monitors equals one pass over all bodies
    const double d[6] = {1e-9, 4e-8, 3e-8, 4e-8, 2e-9, 1e-8};
    for (int k = 0; k < 6; ++k) (k < 3 ? a : b).add(d[k]), all.add(d[k]);
    SkinMonitor m;
    m.merge(a);
    m.merge(b);
    EXPECT_EQ(m.largest_m2, all.largest_m2);
    EXPECT_EQ(m.second_m2, all.second_m2);
    EXPECT_EQ(m.second_m2, 4e-8);  // a tie counts twice
  }
}

TEST(InitialState, MatchesTheFreshSimulationByParticleId) {
  const Scene s = test::scene_from("");  // the paper's 5000 particles
  const InitialState st = initial_state(s);
  ASSERT_EQ(static_cast<int>(st.x.size()), s.particle_count);
  SimOptions o;
  Simulation sim(s, o);
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  for (int id = 0; id < s.particle_count; ++id) {
    ASSERT_EQ(st.x[id], X[id]) << id;
    ASSERT_EQ(st.y[id], Y[id]) << id;
    ASSERT_EQ(st.z[id], Z[id]) << id;
  }
  EXPECT_EQ(st.ball.x, sim.ball_position().x);
  EXPECT_EQ(st.ball.y, sim.ball_position().y);
  EXPECT_EQ(st.ball.z, sim.ball_position().z);
  EXPECT_EQ(st.notes, sim.notes());
  // The lattice itself (no jitter): layers along x from block_x_min_m, spaced by lattice_spacing_m, ids in
  // layer order; with the jitter, every body within jitter_m of its lattice point along each axis.
  const InitialState lat = initial_state(test::scene_from("[initial]\njitter_m = 0.0\n"));
  EXPECT_EQ(lat.x[0], s.block_x_min_m);
  EXPECT_GT(lat.x[s.particle_count - 1], lat.x[0]);
  for (int id = 1; id < s.particle_count; ++id) EXPECT_GE(lat.x[id], lat.x[id - 1]);
  ASSERT_GT(s.initial_jitter_m, 0.0);
  double largest = 0;
  for (int id = 0; id < s.particle_count; ++id)
    for (double d : {st.x[id] - lat.x[id], st.y[id] - lat.y[id], st.z[id] - lat.z[id]}) largest = std::max(largest, std::abs(d));
  EXPECT_LE(largest, s.initial_jitter_m);
  EXPECT_GT(largest, 0.9 * s.initial_jitter_m) << "the jitter should use its whole range over 15000 draws";
  EXPECT_NE(st.ball.x, lat.ball.x);
}

TEST(InitialState, RefusesAnArrayThatDoesNotFitTheVial) {
  const Scene s = test::scene_from("[charge]\nparticle_count = 200000\n");
  EXPECT_THROW(initial_state(s), SceneError);
}

// compactness.csv's two numbers on hand-placed particles: one touching the lateral wall, one a third of a
// diameter from a base, one 0.8 diameters from the lateral wall (near by its surface, not by its centre),
// one 1.2 diameters from it (not near), the rest on the axis.
TEST(Compactness, NearWallFractionAndCentralExtentOnPlacedParticles) {
  const Scene s = test::scene_from(std::string(test::kVialAtRest) + "[charge]\nparticle_count = 10\n");
  Simulation sim(s, SimOptions{});
  const double R = s.vial_radius_m, H = s.half_length_m(), r = s.particle_radius_m(), d = s.particle_diameter_m;
  std::vector<double> xs;
  for (int id = 0; id < 10; ++id) {
    Vec3 p{-0.02 + 0.004 * id, 0.0, 0.0};
    if (id == 0) p = {0.0, R - r, 0.0};                  // gap 0 to the lateral wall
    if (id == 1) p = {H - r - d / 3, 0.0, 0.0};          // gap d/3 to base +
    if (id == 2) p = {0.001, 0.0, -(R - r - 0.8 * d)};   // surface gap 0.8 d (centre gap 1.3 d): near
    if (id == 3) p = {0.003, R - r - 1.2 * d, 0.0};      // gap 1.2 d: not near
    sim.set_body(id, p, {0, 0, 0});
    xs.push_back(p.x);
  }
  sim.set_body(-1, {0.0, 0.0, 0.012}, {0, 0, 0});  // the ball (not counted)
  const Compactness c = compactness(s, sim);
  EXPECT_DOUBLE_EQ(c.near_wall_fraction, 0.3);
  EXPECT_DOUBLE_EQ(c.x_extent90_m, quantile(xs, 0.95) - quantile(xs, 0.05));
  std::vector<double> v = xs;
  EXPECT_DOUBLE_EQ(quantile_select(v, 0.3), quantile(xs, 0.3));
}
