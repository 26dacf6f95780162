// Writes the trajectory harness's seed: a short trajectory of the harness's own scene (fuzz_common.h),
// recorded by this build, as the payload the harness takes (the saved file without its magic and its
// SHA-256). tests/fuzz/run.sh makes it before every run, so the seed cannot go stale when the scene's
// defaults or the trajectory format change. Usage: millviz_fuzz_seed <output file>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz_common.h"
#include "io.h"
#include "trajectory.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output file>\n", argv[0]);
    return 2;
  }
  try {
    const millviz::Scene& s = millviz::fuzz::trajectory_scene();
    millviz::TrajectoryNeeds needs;
    needs.thresholds_m = {s.ignition_gap_m};  // a proximity log as well, so that its fields are in the seed
    needs.t_relax_s = 0;
    needs.energy = true;
    needs.compactness = true;
    millviz::Trajectory t(s, needs, 1);
    t.extend(4000);  // 0.02 s: impacts, candidates, indicator rows
    const std::filesystem::path tmp = std::string(argv[1]) + ".traj";
    t.save(tmp);
    const std::string file = millviz::read_file(tmp);
    std::filesystem::remove(tmp);
    if (file.size() < 8 + 64) throw std::runtime_error("saved trajectory too short");
    std::ofstream(argv[1], std::ios::binary) << file.substr(8, file.size() - 8 - 64);
    std::printf("seed %s: %zu bytes (trajectory format %.8s)\n", argv[1], file.size() - 72, file.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seed: %s\n", e.what());
    return 1;
  }
  return 0;
}
