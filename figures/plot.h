// Plots with cairo and Pango (docs/figures.md "How they are drawn"): panels with axes, "nice" ticks (linear
// or log), labels with units, legends placed where no data is, vertical marker lines, or an embedded
// image; laid out for a stated physical width (a journal's single or double column) in points, and written
// as PNG (300 ppi), SVG (text as <text> elements) and PDF (one page of that size). Text is Pango markup
// ("&#945;<sub>cum</sub>", "s<sup>&#8722;1</sup>") set in DejaVu Sans from a font configuration that holds
// only that file, with fixed font options, so the bytes do not depend on the machine's fonts.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "text.h"  // markup_escape, figure_font_path

namespace millviz {

// A journal's column widths [cm] and the raster resolution of PNGs and of renders inside figures [1/inch].
constexpr double kSingleColumnCm = 8.5, kDoubleColumnCm = 17.5, kFigurePpi = 300;
// Font sizes [pt] at the figure's stated size: panel titles and axis labels, tick labels and legends.
constexpr double kLabelPt = 8, kTickPt = 7;

struct Series {
  std::string label;            // legend entry, Pango markup (empty: none)
  std::vector<double> x, y;
  enum Style { Line, Step, Points, LinePoints } style = Line;
  int colour = 0;               // index into a fixed palette
  bool dashed = false;
  std::vector<double> y_lo, y_hi;  // when set (same size as x): a translucent band between them under the line
};

struct Panel {
  std::string title;            // Pango markup, e.g. "(a) &#945; of three neighbours"
  std::string xlabel, ylabel;   // Pango markup with units, e.g. "t [s]"
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;  // xmin == xmax: automatic
  bool logx = false, logy = false;
  std::vector<Series> series;
  // Vertical marker lines (e.g. inversion points): dashed when at most kMaxFullMarks of them fall in the
  // axes, otherwise light ticks along the upper axis, so that they never hide the data.
  std::vector<double> vlines;
  std::string image_png;        // when set, the panel shows this image instead of axes
  bool legend = true;
  bool legend_bottom_right = false;  // the first corner tried; the legend goes where it covers no data
};
constexpr int kMaxFullMarks = 6;

struct Figure {
  double width_cm = kDoubleColumnCm, height_cm = 7;  // the size it is printed at
  int rows = 1, cols = 1;
  // Not drawn (a journal sets captions as text): the PDF's subject and the SVG's <desc>; the caption a
  // reader sees is in index.md and the report.
  std::string caption;
  std::vector<Panel> panels;    // row-major
};

// A number as markup with `digits` significant digits: plain between 0.01 and 10^4, else as
// "7×10<sup>−4</sup>"; a typographic minus.
std::string number_markup(double v, int digits = 4);
// The PNG's size [px] of a figure at kFigurePpi.
int figure_width_px(const Figure& f);
int figure_height_px(const Figure& f);
// Writes <stem>.png, <stem>.svg and <stem>.pdf atomically. Throws std::invalid_argument naming the figure
// when its text is not valid markup or an embedded image would print below kFigurePpi.
void write_figure(const Figure& f, const std::filesystem::path& stem);

}  // namespace millviz
