// The paper's Figures 2-6 (docs/figures.md): each recipe names the runs it needs, draws its figure from
// their output folders and writes the CSV of exactly the plotted data. The claims are validation/'s.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "claims.h"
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

// Figure 6's panels, one per varied parameter (k, nu, d_ig): the panel's title (markup) and its runs;
// figure6_label: a run's legend entry in panel g, its name and the varied parameter's value (markup).
struct Figure6Panel {
  std::string title;
  std::vector<std::string> runs;
};
const std::vector<Figure6Panel>& figure6_panels();
std::string figure6_label(std::size_t g, const std::string& run, const Scene& s);

// Figures 3, 4(b), 5 and 6 over seeds: the median and the 5-95 % band of the seeds of each run
// (`runs`: run name -> its seeds). Writes fig<N>_seeds.png/.svg/.pdf/.csv (fig4b_seeds for Figure 4).
FigureOutput make_band_figure(int number, const std::map<std::string, std::vector<RunData>>& runs,
                              const std::filesystem::path& out);

}  // namespace millviz
