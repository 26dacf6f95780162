// `millviz figures`: the paper's Figures 2-6 from one seed of each run they name (docs/figures.md), or
// Figures 3-6 with bands over the seeds of the Table 1 ensemble (`--seeds N`).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace millviz {

// which: figure numbers ("2" ... "6") or "all" (empty: all). Writes OUT (default out/figures): the
// figures (PNG, SVG, PDF, CSV), runs/, index.md, validate.md, claims.json.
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

}  // namespace millviz
