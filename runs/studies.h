// Studies of the engine itself rather than of the paper: `millviz convergence` (error against wall time
// over time steps and wall schemes, docs/accuracy.md) and `millviz bench` (throughput, the proximity log's
// overhead, the replay's time, docs/speed.md).
#pragma once

#include <string>
#include <vector>

namespace millviz {

struct ConvergenceRequest {
  std::string scene;
  std::vector<double> dts;           // [s] time steps (empty: 20e-6 down to 0.3125e-6, halving)
  std::vector<std::string> schemes;  // wall schemes: explicit, exact (empty: both)
  double h_long = 0.12;              // [s] long horizon after the branch point (impact statistics, alpha_cum)
  double h_short = 1e-3;             // [s] trajectory-error horizon after the branch point
  int threads = 1;
  std::string out;                   // default out/convergence/<scene>
};
int convergence_command(const ConvergenceRequest& req);

struct BenchRequest {
  std::string scene = "run01";
  int threads = 1;
  std::string reading;          // empty: the scene's own
  long steps = 13699;           // timed steps per repetition (one swing at 14.6 Hz)
  int reps = 3;                 // the median is reported
  // "step" (DEM throughput), "proximity" (the same with the proximity log recorded: its overhead),
  // "proximity-thread" (the log on its own thread), "replay" (the scene's reaction replayed on its cached
  // trajectory: time per replay, log size)
  std::string mode = "step";
  std::string trajectory_file;  // replay mode: a trajectory file to replay on instead of the scene's cache entry
  int particles = 0;            // > 0: this many particles (see bench_scene in runs/bench.cpp)
  std::string vial = "same";    // with particles: "same" vial (a denser powder) or "scaled" (the same density)
};
int bench_command(const BenchRequest& req);

}  // namespace millviz
