// The paper's Figures 2-6 (README "Figures"): each recipe names the runs it needs, draws its figure from
// their output folders and writes the CSV of exactly the plotted data; claims() compares the paper's
// statements with what the runs measured (validate.md).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "scene.h"

namespace millviz {

// What a figure recipe reads from a run's output folder.
struct RunData {
  std::string name;
  Scene scene;
  std::filesystem::path dir;
  std::vector<double> t_ig;                 // [s] per particle id, +inf: never
  std::vector<double> ac_t, ac;             // alpha_cum.csv
  struct Hist {
    double t_s = 0;
    std::vector<double> x_m, f_per_m;
  };
  std::vector<Hist> hists;                  // x_histograms.csv
  struct Imp {
    double t_s, speed_m_s, ke_before_j, ke_after_j;
    int wall;
  };
  std::vector<Imp> impacts;                 // impacts.csv
  double t05_s = -1;                        // manifest: t at alpha_cum = 0.5
};
RunData load_run(const std::string& name, const std::filesystem::path& dir);

struct FigureRecipe {
  int number;
  std::string title;
  std::vector<std::string> runs;  // embedded scenes it needs
};
const std::vector<FigureRecipe>& figure_recipes();

struct FigureOutput {
  int number;
  std::string caption;             // with the parameters used
  std::vector<std::string> files;  // relative to the output folder
};
// Draws figure `number` into `out` from the loaded runs. Figure 2 renders its panels with the OSMesa renderer.
FigureOutput make_figure(int number, const std::map<std::string, RunData>& runs, const std::filesystem::path& out);

struct Claim {
  std::string claim, paper, measured, verdict;
};
std::vector<Claim> claims(const std::map<std::string, RunData>& runs);

}  // namespace millviz
