// The scene of the trajectory harness, shared with the program that makes its seed (fuzz_seed.cpp), so
// that the seed always has the harness's mechanical hash and the current trajectory format.
#pragma once

#include "scene.h"

namespace millviz::fuzz {
inline const Scene& trajectory_scene() {  // a small charge: each input builds its engine
  static const Scene s = parse_scene(
      {"fuzz-traj.toml", "base = \"run01\"\n[charge]\nparticle_count = 20\n[output]\nsnapshot_times_s = []\n"});
  return s;
}
}  // namespace millviz::fuzz
