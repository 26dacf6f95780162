// `millviz bench`: DEM throughput, the proximity log's overhead, and the replay time (docs/speed.md).
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "constants.h"
#include "io.h"
#include "pipeline.h"
#include "proximity.h"
#include "replay.h"
#include "run.h"
#include "simulation.h"
#include "step_loop.h"
#include "studies.h"
#include "trajectory_store.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {
// The bench scene: the scene with another reading and/or N particles. For N particles in the same vial
// the initial array is packed closer, so that it fits: a cubic lattice of spacing (pi R^2 L / N)^(1/3)
// over 90 % of the vial's radius and length (same particle size and mass), so the powder is N / N0 times
// denser. With the vial scaled, every length of the vial and of the initial array (radius, length, the
// array's disc radius and first layer, the ball's start) is (N / N0)^(1/3) times the scene's and the
// lattice spacing is kept: the same powder density, the same particle and ball.
Scene bench_scene(const std::string& scene_arg, const std::string& reading_arg, int particles, bool scale_vial) {
  Scene s = load_scene(scene_arg);
  const std::string reading = reading_arg.empty() ? s.reading : reading_arg;  // empty: the scene's own
  if (reading == s.reading && particles <= 0) return s;
  if (s.source.rfind("scenes/", 0) != 0)
    throw SceneError("--reading and --particles work with embedded scenes; set them in " + s.source);
  std::string text = "base = \"" + s.name + "\"\n[contacts]\nreading = \"" + reading + "\"\n";
  if (particles > 0 && scale_vial) {
    const double f = std::cbrt(static_cast<double>(particles) / s.particle_count);  // [-] length factor
    text += "[vial]\nradius_m = " + fmt(f * s.vial_radius_m) + "\nlength_m = " + fmt(f * s.vial_length_m) +
            "\n[charge]\nparticle_count = " + std::to_string(particles) + "\n[initial]\nblock_radius_m = " +
            fmt(f * s.block_radius_m) + "\nblock_x_min_m = " + fmt(f * s.block_x_min_m) + "\nball_position_m = [" +
            fmt(f * s.ball_position_m[0]) + ", " + fmt(f * s.ball_position_m[1]) + ", " + fmt(f * s.ball_position_m[2]) + "]\n";
  } else if (particles > 0) {
    const double R = 0.9 * (s.vial_radius_m - s.particle_radius_m()), L = 0.9 * (s.vial_length_m - s.particle_diameter_m);
    const double a = std::min(s.lattice_spacing_m, std::cbrt(kPi * R * R * L / particles));
    text += "[charge]\nparticle_count = " + std::to_string(particles) + "\n[initial]\nlattice_spacing_m = " + fmt(a) +
            "\nblock_radius_m = " + fmt(R) + "\nblock_x_min_m = " + fmt(-0.5 * L) + "\nball_position_m = [0.0, 0.0, 0.0]\n";
  }
  return parse_scene({"bench.toml", text});
}

// Replay mode: the time of one replay of the scene's reaction on its cached trajectory, and the log's size.
int bench_replay(const Scene& s, int threads, int reps, const std::string& trajectory_file) {
  const fs::path f = trajectory_file.empty() ? TrajectoryStore(TrajectoryStore::default_dir()).file_for(s) : fs::path(trajectory_file);
  if (!fs::exists(f)) throw SceneError("no cached trajectory for " + s.name + " (" + f.string() + "): run `millviz run " + s.name + "` first");
  auto tr = Trajectory::load(f, s, threads);
  const ReactionParams p = ReactionParams::from(s);
  std::vector<double> ms;
  ReplayOutcome o;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    o = replay_reaction(*tr, p, s.dt_s, s.seed);
    ms.push_back(seconds_since(t0) * 1e3);
  }
  std::sort(ms.begin(), ms.end());
  const double T = tr->steps() * s.dt_s;
  const double rec = tr->proximity_start_step() >= 0 ? (tr->steps() - tr->proximity_start_step()) * s.dt_s : 0;
  std::printf("replay of %s on %.4g s of cached trajectory (proximity log over the last %.4g s, %zu intervals, "
              "%.3g intervals and %.3g MB per simulated second of log, thresholds", s.name.c_str(), T, rec,
              tr->proximity_intervals(), rec > 0 ? tr->proximity_intervals() / rec : 0.0,
              rec > 0 ? tr->proximity_intervals() * sizeof(ProximityInterval) / rec / 1e6 : 0.0);
  for (double d : tr->needs().thresholds_m) std::printf(" %g", d);
  std::printf(" m): %d ignited\nmedian of %d replays: %.1f ms (min %.1f, max %.1f)\n", o.result.ignited_count(), reps,
              ms[ms.size() / 2], ms.front(), ms.back());
  return kOk;
}

// Step and proximity modes: particle-steps per second after two swings of relaxation.
int bench_steps(const Scene& s, int threads, long steps, int reps, const std::string& mode) {
  SimOptions opt;
  opt.threads = threads;
  Simulation sim(s, opt);
  const long relax = std::lround(2.0 * s.period_s() / s.dt_s);
  std::printf("bench: %d particles + 1 ball, nu = %g Hz, reading = %s, wall scheme = %s, threads = %d, mode = %s, "
              "vial radius %g m and length %g m\n", s.particle_count, s.frequency_hz, s.reading.c_str(),
              wall_scheme_name(s.wall_scheme), threads, mode.c_str(), s.vial_radius_m, s.vial_length_m);
  std::printf("relaxing for two swings (%ld steps)...\n", relax);
  std::fflush(stdout);
  StepLoop loop;
  loop.advance(sim, relax);
  std::unique_ptr<ProximityRecorder> prox;
  if (mode == "proximity" || mode == "proximity-thread") {
    prox = ProximityRecorder::for_scene(shared_proximity_thresholds(s), s);
    prox->set_own_thread(mode == "proximity-thread");
    prox->set_timing(true);
    loop.add(Trigger::always(), [&](const Simulation& sm) { prox->after_step(sm); });
  }
  std::vector<double> rates;
  for (int r = 0; r < reps; ++r) {
    const long b0 = sim.neighbour_builds();
    const auto t0 = Clock::now();
    loop.advance(sim, sim.step_index() + steps);
    if (prox) prox->candidate_pairs();  // waits for the log's thread to record every step
    const double el = seconds_since(t0);
    const double rate = (s.particle_count + 1.0) * steps / el;
    rates.push_back(rate);
    std::printf("rep %d: %ld steps in %.3f s, %.4g particle-steps/s, %ld neighbour builds, %zu pairs in list", r + 1,
                steps, el, rate, sim.neighbour_builds() - b0, sim.neighbour_pairs());
    if (prox)
      std::printf(", proximity: %ld candidate-list builds, %zu candidate pairs, %.4g exact pair checks per step, %zu intervals",
                  prox->builds(), prox->candidate_pairs(), static_cast<double>(prox->pair_checks()) / ((r + 1) * steps),
                  prox->interval_count());
    std::printf("\n");
    std::fflush(stdout);
  }
  if (prox) {
    const auto pt = prox->phase_times();
    const double us = pt.steps > 0 ? 1e6 / pt.steps : 0;
    std::printf("proximity log per step (all reps, wall time): mean position and scan %.1f us, list builds %.1f us, "
                "band test %.1f us, exact checks %.1f us\n", pt.mean_and_scan_s * us, pt.build_s * us, pt.band_s * us,
                pt.exact_s * us);
  }
  std::sort(rates.begin(), rates.end());
  std::printf("median of %d reps (min %.4g, max %.4g)\n", reps, rates.front(), rates.back());
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("peak memory %.1f MB, %.0f bytes per particle\n", ru.ru_maxrss / 1024.0, ru.ru_maxrss * 1024.0 / (s.particle_count + 1));
  std::printf("particle-steps/s: %.6g\n", rates[rates.size() / 2]);
  return kOk;
}

}  // namespace

int bench_command(const BenchRequest& req) {
  if (req.vial == "scaled" && req.particles <= 0)
    throw SceneError("--vial scaled needs --particles N (the particle count the vial is scaled to)");
  const Scene s = bench_scene(req.scene, req.reading, req.particles, req.vial == "scaled");
  if (req.mode == "replay") return bench_replay(s, req.threads, req.reps, req.trajectory_file);
  return bench_steps(s, req.threads, req.steps, req.reps, req.mode);
}

}  // namespace millviz
