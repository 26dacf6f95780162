// Plots with cairo (docs/figures.md): panels with axes, "nice" ticks (linear or log), labels with units,
// legends, vertical marker lines, or an embedded image; written as PNG, SVG and PDF. Text uses DejaVu Sans
// loaded by path through cairo-ft with fixed font options (grey antialiasing, no hinting), so the bytes do
// not depend on the machine's font configuration.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace millviz {

struct Series {
  std::string label;            // legend entry (empty: none)
  std::vector<double> x, y;
  enum Style { Line, Step, Points, LinePoints } style = Line;
  int colour = 0;               // index into a fixed palette
  bool dashed = false;
  std::vector<double> y_lo, y_hi;  // when set (same size as x): a translucent band between them under the line
};

struct Panel {
  std::string title;            // e.g. "(a) alpha of three neighbours"
  std::string xlabel, ylabel;   // with units, e.g. "t [s]"
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;  // xmin == xmax: automatic
  bool logx = false, logy = false;
  std::vector<Series> series;
  std::vector<double> vlines;   // dashed vertical lines (e.g. inversion points)
  std::string image_png;        // when set, the panel shows this image instead of axes
  bool legend = true;
  bool legend_bottom_right = false;  // default: top left inside the axes
};

struct Figure {
  int width_px = 1200, height_px = 800;
  int rows = 1, cols = 1;
  std::string caption;          // drawn under the panels
  std::vector<Panel> panels;    // row-major
};

// Font file used for every figure; throws when it is missing (package fonts-dejavu-core).
const std::filesystem::path& figure_font_path();
// Writes <stem>.png, <stem>.svg and <stem>.pdf (one page, width_px x height_px points) atomically.
void write_figure(const Figure& f, const std::filesystem::path& stem);

}  // namespace millviz
