// `millviz table1`: all sixteen runs of Table 1 from three trajectories (one per frequency), a folder per
// run and OUT/table1.csv (docs/commands.md "Command table").
#pragma once

#include <filesystem>
#include <string>

namespace millviz {

struct Table1Request {
  int threads = 1;                // engine threads
  std::filesystem::path out;      // default out/
  bool no_cache = false;          // a private cache folder OUT/table1-cache instead of the user's
  bool progress = true;
  std::string keys_file;          // a TOML file of keys laid over every run's own (empty: the embedded runs as they are)
};
// Returns the worst exit status of the runs (kNoIgnition counts as success).
int table1_command(const Table1Request& req);

}  // namespace millviz
