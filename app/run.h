// Planning and running of `millviz run`: which observers a scene's outputs need, the step loop
// with progress, and the output files (manifest, CSVs, VTK snapshots), all written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scene.h"

namespace millviz {

class TrajectoryStore;
class CommandProgress;

struct RunRequest {
  std::string scene_arg;           // name or path
  double t_end_s = -1;             // < 0: scene's [integration] t_end_s
  int threads = 1;
  std::filesystem::path out_dir;   // empty: out/<scene>
  bool progress = true;            // progress line on stderr (when it is a terminal)
  bool video = false;              // write out/<scene>/<scene>.mp4
  std::vector<double> still_times_s;  // PNG stills at these times [s]
  bool no_cache = false;           // run_command: neither read nor write the trajectory cache (checkpoints go to the output folder)
  TrajectoryStore* store = nullptr;  // run_scene: the trajectory store (null: none; checkpoints go to the output folder)
  double checkpoint_every_s = 60;  // wall seconds between checkpoints of the trajectory (0: after every chunk)
  std::vector<double> thresholds_m;  // proximity thresholds (empty: every d_ig of the scenes sharing the trajectory)
  const CommandProgress* command = nullptr;  // the command of several runs this one belongs to (its progress line names it)
  bool verbose = true;             // summary lines on stdout
  bool keep_trajectory = false;    // hold the trajectory in the store's memory for the next run of this process
  bool log_thread = false;         // record the proximity log on a thread of its own (commands of one process on a multi-core machine)
  bool engine_on_log_core = false;  // with log_thread: until the log starts, the engine also steps on the log's core (threads + 1)
  double inject_nonfinite_s = -1;  // tests: a particle's velocity becomes NaN at this time [s]
};

// True when each of `processes` processes stepping `engine_threads` engine threads can also have a core
// of its own for its proximity log's thread.
bool log_thread_default(int engine_threads = 1, int processes = 1);

// Exit status of the CLI.
enum ExitCode { kOk = 0, kRuntimeFailure = 1, kBadInput = 2, kRefused = 3, kNonFinite = 4, kNoIgnition = 5 };

struct RunSummary {
  std::string scene, end_reason, source;
  int status = 0;
  double t01 = -1, t05 = -1, t09 = -1;  // [s] alpha_cum = 0.1, 0.5, 0.9 (-1: not reached)
  double alpha_cum_final = 0;
  int ignited = 0;
  double wall_s = 0;
};
// The run pipeline (app/pipeline.h) for one scene, with the trajectory store req.store.
RunSummary run_scene(const RunRequest& req);
// run_scene with the default store (none with --no-cache).
int run_command(const RunRequest& req);
int check_command(const std::string& scene_arg, double dt_override);
int list_command();
int convergence_command(const std::string& scene_arg, std::vector<double> dts, std::vector<std::string> schemes,
                        double h_long, double h_short, int threads, const std::string& out_dir);
int figures_command(const std::vector<std::string>& which, const std::string& out_dir, int threads, bool progress = true);
// Figures 3, 4(b), 5 and 6 with the median and a 5-95 % band over seeds, from an ensemble (run or resumed).
struct FiguresSeedsRequest {
  std::vector<std::string> which;
  int seeds = 8, jobs = 1, threads = 1;
  std::vector<std::string> readings = {"design"};  // the default scenes' reading
  std::filesystem::path out, ensemble;  // defaults out/figures, out/ensemble
  bool progress = true;
};
int figures_seeds_command(const FiguresSeedsRequest& req);
// keys_file: a TOML file of keys laid over every run's own (empty: the embedded runs as they are).
int table1_command(int threads, const std::string& out_dir, bool no_cache, bool progress = true,
                   const std::string& keys_file = "");
// DIR/report/index.html over the outputs folder DIR (default out): Table 1, Figures 2-6, run01's video,
// the checks against the paper, the ensemble, each run's provenance; what is missing, with its command.
int report_command(const std::string& out_dir);
// `millviz cache list`: every trajectory in the cache (scene, seed, reading, simulated time, size, last use).
int cache_list_command();
// `millviz cache clean`: removes the trajectories not used for `older_than_days` (or all), leaving alone
// any entry another millviz process holds.
int cache_clean_command(double older_than_days, bool all);
// mode: "step" (DEM throughput), "proximity" (the same with the proximity log recorded: its overhead),
// "replay" (replay of the scene's reaction on its cached trajectory: time per replay, log size).
// `trajectory_file` (replay mode): a trajectory file to replay on instead of the scene's cache entry.
int bench_command(const std::string& scene_arg, int threads, const std::string& reading, long steps, int reps,
                  const std::string& mode, const std::string& trajectory_file = "", int particles = 0,
                  const std::string& vial = "same");

}  // namespace millviz
