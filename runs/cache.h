// `millviz cache`: what the trajectory cache holds, and cleaning it (docs/outputs.md "What the cache holds, and cleaning it").
#pragma once

namespace millviz {

// Every trajectory in the cache (scene, seed, reading, simulated time, size, last use).
int cache_list_command();
// Removes the trajectories not used for `older_than_days` (or all), leaving alone any entry another
// millviz process holds.
int cache_clean_command(double older_than_days, bool all);

}  // namespace millviz
