// Planning and running of `millviz run`: which observers a scene's outputs need, the step loop
// with progress, and the output files (manifest, CSVs, VTK snapshots), all written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scene.h"

namespace millviz {

struct RunRequest {
  std::string scene_arg;           // name or path
  double t_end_s = -1;             // < 0: scene's [integration] t_end_s
  int threads = 1;
  std::filesystem::path out_dir;   // empty: out/<scene>
  bool progress = true;            // progress line on stderr (when it is a terminal)
  bool video = false;              // write out/<scene>/<scene>.mp4
  std::vector<double> still_times_s;  // PNG stills at these times [s]
};

// Exit status of the CLI.
enum ExitCode { kOk = 0, kRuntimeFailure = 1, kBadInput = 2, kRefused = 3, kNonFinite = 4, kNoIgnition = 5 };

int run_command(const RunRequest& req);
int check_command(const std::string& scene_arg, double dt_override);
int list_command();
int bench_command(const std::string& scene_arg, int threads, const std::string& reading, long steps, int reps);

}  // namespace millviz
