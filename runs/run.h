// One run of a scene (`run_scene`): what every command that runs scenes calls, with its request and
// summary, and the CLI's exit codes. The stages are in runs/pipeline.h.
#pragma once

#include <filesystem>
#include <functional>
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
  CommandProgress* command = nullptr;  // the command of several runs this one belongs to (its progress line names it)
  bool verbose = true;             // summary lines on stdout
  bool keep_trajectory = false;    // hold the trajectory in the store's memory for the next run of this process
  bool log_thread = false;         // record the proximity log on a thread of its own (commands of one process on a multi-core machine)
  bool engine_on_log_core = false;  // with log_thread: until the log starts, the engine also steps on the log's core (threads + 1)
  double inject_nonfinite_s = -1;  // tests: a particle's velocity becomes NaN at this time [s]
  // about twice a second while the trajectory is extended: (simulated time [s], horizon [s]) (the Python module)
  std::function<void(double, double)> on_progress;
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
// The run pipeline (runs/pipeline.h) for one scene, with the trajectory store req.store.
RunSummary run_scene(const RunRequest& req);
// run_scene with the default store (none with --no-cache).
int run_command(const RunRequest& req);

}  // namespace millviz
