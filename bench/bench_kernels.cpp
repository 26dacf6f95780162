// Google Benchmark micro-benchmarks of the engine kernels: neighbour build, force pass, whole step.
// The state is a gas of particles spread uniformly through the vial with speeds of a few m/s, as
// the relaxed paper scene has them in flight (median 3 m/s at an inversion point).
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>

#include "scene.h"
#include "simulation.h"

using namespace millviz;

namespace {
std::unique_ptr<Simulation> make_gas(int threads) {
  Scene s = load_scene("run01");
  SimOptions o;
  o.threads = threads;
  auto simp = std::make_unique<Simulation>(s, o);
  Simulation& sim = *simp;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double H = s.half_length_m() - s.particle_radius_m(), R = s.vial_radius_m - s.particle_radius_m();
  for (int i = 0; i < s.particle_count; ++i) {
    double y, z;
    do {
      y = R * u(rng);
      z = R * u(rng);
    } while (y * y + z * z > R * R);
    sim.set_body(i, {H * u(rng), y, z}, {3 * u(rng), 3 * u(rng), 3 * u(rng)});
  }
  sim.refresh();
  return simp;
}
}  // namespace

static void BM_NeighbourBuild(benchmark::State& st) {
  auto simp = make_gas(static_cast<int>(st.range(0)));
  Simulation& sim = *simp;
  for (auto _ : st) sim.build_neighbours();
  st.SetItemsProcessed(st.iterations() * sim.particle_count());
}
BENCHMARK(BM_NeighbourBuild)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

static void BM_ForcePass(benchmark::State& st) {
  auto simp = make_gas(static_cast<int>(st.range(0)));
  Simulation& sim = *simp;
  for (auto _ : st) sim.compute_forces();
  st.SetItemsProcessed(st.iterations() * sim.particle_count());
}
BENCHMARK(BM_ForcePass)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

static void BM_Step(benchmark::State& st) {
  auto simp = make_gas(static_cast<int>(st.range(0)));
  Simulation& sim = *simp;
  for (auto _ : st) sim.step();
  st.SetItemsProcessed(st.iterations() * (sim.particle_count() + 1));
}
BENCHMARK(BM_Step)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
