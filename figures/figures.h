// The paper's Figures 2-6 (README "Figures"): each recipe names the runs it needs, draws its figure from
// their output folders and writes the CSV of exactly the plotted data; claims() compares the paper's
// statements with what the runs measured (validate.md).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "run_folder.h"
#include "scene.h"

namespace millviz {

struct FigureDraft;
// One paper figure: its number, title, the runs it needs and the function that draws it.
struct FigureRecipe {
  int number;
  std::string title;
  std::vector<std::string> runs;  // embedded scenes it needs
  void (*draw)(const std::map<std::string, RunData>& runs, FigureDraft& d);
};
const std::vector<FigureRecipe>& figure_recipes();

struct FigureOutput {
  int number;
  std::string caption;             // with the parameters used
  std::vector<std::string> files;  // relative to the output folder
};
// Draws figure `number` into `out` from the loaded runs. Figure 2 renders its panels with the OSMesa renderer.
FigureOutput make_figure(int number, const std::map<std::string, RunData>& runs, const std::filesystem::path& out);

// Figures 3, 4(b), 5 and 6 over seeds: the median and the 5-95 % band of the seeds of each run
// (`runs`: run name -> its seeds). Writes fig<N>_seeds.png/.svg/.pdf/.csv (fig4b_seeds for Figure 4).
FigureOutput make_band_figure(int number, const std::map<std::string, std::vector<RunData>>& runs,
                              const std::filesystem::path& out);

struct Claim {
  std::string claim, paper, measured, verdict;
};
std::vector<Claim> claims(const std::map<std::string, RunData>& runs);

// A run dies out when fewer than 10 particles ignite (issue rule for ensembles and figures).
constexpr int kDiesOutBelowIgnited = 10;
inline bool dies_out(int ignited) { return ignited < kDiesOutBelowIgnited; }

// Relaxation (the paper: "information about starting conditions is lost within two cycles"): of the
// particle pairs that are nearest neighbours in `initial` (centre distance <= 1.05 `spacing_m`), the share
// [-] still that close in each of `later`.
std::vector<double> neighbour_pairs_kept(const SnapshotFile& initial, const std::vector<SnapshotFile>& later, double spacing_m);

}  // namespace millviz
