#include "plot.h"
#include "constants.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "io.h"
#include "text.h"

namespace millviz {

namespace fs = std::filesystem;

std::string number_markup(double v, int digits) {
  if (!std::isfinite(v)) return std::isnan(v) ? "NaN" : v > 0 ? "\u221e" : "\u2212\u221e";
  const std::string minus = v < 0 ? "\u2212" : "";
  const double a = std::abs(v);
  char b[48];
  if (a == 0 || (a >= 0.01 && a < 1e4)) {
    std::snprintf(b, sizeof b, "%.*g", digits, a);
    return minus + b;
  }
  int e = static_cast<int>(std::floor(std::log10(a)));
  double m = a / std::pow(10.0, e);
  std::snprintf(b, sizeof b, "%.*g", digits, m);
  if (std::string(b) == "10") m = 1, ++e, std::snprintf(b, sizeof b, "1");
  const std::string mant = std::string(b) == "1" ? "" : std::string(b) + "\u00d7";
  return minus + mant + "10<sup>" + (e < 0 ? "\u2212" : "") + std::to_string(std::abs(e)) + "</sup>";
}

namespace {

constexpr double kPtPerCm = 72.0 / 2.54;

// Colour-blind-safe palette (Okabe and Ito 2008).
const double kPalette[][3] = {{0.000, 0.447, 0.698}, {0.835, 0.369, 0.000}, {0.000, 0.620, 0.451},
                              {0.800, 0.475, 0.655}, {0.902, 0.624, 0.000}, {0.337, 0.706, 0.914},
                              {0.941, 0.894, 0.259}, {0.0, 0.0, 0.0}};

// A text item of the SVG: the left end of its baseline [pt], its rotation [degrees], size [pt], markup.
struct SvgText {
  double x, y, angle_deg, size;
  std::string markup;
};

// Draws text on one surface; on the SVG surface it records the text instead (written as <text>).
struct Text {
  cairo_t* cr;
  std::vector<SvgText>* svg = nullptr;
  std::string figure;  // for errors

  using Layout = TextLayout;
  Layout layout(const std::string& text, double size) const { return text_layout(cr, text, size, figure); }
  double width(const std::string& m, double size) const { return m.empty() ? 0 : layout(m, size).w; }
  double height(double size) const { return layout("Ag", size).h; }
  // Text anchored at (x, y) [pt]: ax, ay in [0, 1] of its logical box (0: left/top, 1: right/bottom),
  // rotated by `angle` [rad] about the anchor.
  void draw(double x, double y, const std::string& m, double size, double ax, double ay, double angle = 0) const {
    if (m.empty()) return;
    const Layout l = layout(m, size);
    const double ox = -ax * l.w, oy = -ay * l.h;
    if (svg) {  // one <text> per line, the lines' pitch from the layout's height
      const int lines = 1 + static_cast<int>(std::count(m.begin(), m.end(), '\n'));
      std::size_t start = 0;
      for (int k = 0; k < lines; ++k) {
        const std::size_t end = std::min(m.find('\n', start), m.size());
        const double by = oy + l.baseline + k * l.h / lines;
        svg->push_back({x + std::cos(angle) * ox - std::sin(angle) * by, y + std::sin(angle) * ox + std::cos(angle) * by,
                        angle * 180 / kPi, size, m.substr(start, end - start)});
        start = end + 1;
      }
      return;
    }
    cairo_save(cr);
    cairo_translate(cr, x, y);
    cairo_rotate(cr, angle);
    cairo_move_to(cr, ox, oy);
    cairo_set_source_rgb(cr, 0, 0, 0);
    pango_cairo_show_layout(cr, l.layout.get());
    cairo_restore(cr);
  }
};

// ---- ticks ----

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> t;
  if (!(hi > lo)) return t;
  const double raw = (hi - lo) / target, mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step && t.size() < 40; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

// Decimals that show every tick of spacing `step` exactly (0.25 -> 2, 5e-4 -> 4).
int tick_decimals(double step) {
  for (int d = 0; d < 10; ++d) {
    const double s = step * std::pow(10.0, d);
    if (std::abs(s - std::round(s)) < 1e-6 * std::max(1.0, s)) return d;
  }
  return 10;
}

// A tick label as markup: a typographic minus; powers of ten as 10 with a superscript on log axes.
std::string tick_label(double v, bool log, int decimals) {
  char b[48];
  if (log) {
    const int e = static_cast<int>(std::round(std::log10(v)));
    if (e == 0) return "1";
    std::snprintf(b, sizeof b, "10<sup>%s%d</sup>", e < 0 ? "\u2212" : "", std::abs(e));
    return b;
  }
  std::snprintf(b, sizeof b, "%.*f", decimals, std::abs(v));
  return (v < 0 ? "\u2212" : "") + std::string(b);
}

void auto_range(const Panel& p, bool x_axis, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : p.series)
    for (const auto* vs : {x_axis ? &s.x : &s.y, x_axis ? &s.x : &s.y_lo, x_axis ? &s.x : &s.y_hi})  // bands count
      for (double v : *vs)
        if (std::isfinite(v) && (!(x_axis ? p.logx : p.logy) || v > 0)) lo = std::min(lo, v), hi = std::max(hi, v);
  const bool log = x_axis ? p.logx : p.logy;
  if (!std::isfinite(lo)) lo = log ? 1e-3 : 0, hi = 1;
  if (hi == lo) hi = lo + (lo == 0 ? 1 : std::abs(lo) * 0.1);
  if (log) {
    lo = std::pow(10.0, std::floor(std::log10(lo)));
    hi = std::pow(10.0, std::ceil(std::log10(hi)));
  } else if (!x_axis) {
    const double m = 0.05 * (hi - lo);
    lo -= m, hi += m;
  }
}

std::vector<double> axis_ticks(bool log, double lo, double hi) {
  if (!log) return nice_ticks(lo, hi, 5);
  std::vector<double> t;
  for (double e = std::ceil(std::log10(lo) - 1e-9); e <= std::log10(hi) + 1e-9 && t.size() < 40; e += 1) t.push_back(std::pow(10.0, e));
  return t;
}

std::vector<std::string> tick_labels(const std::vector<double>& ticks, bool log) {
  const int d = ticks.size() > 1 ? tick_decimals(ticks[1] - ticks[0]) : 0;
  std::vector<std::string> l;
  for (double v : ticks) l.push_back(tick_label(v, log, d));
  return l;
}

// ---- one panel's axes ----

// The data ranges x0..x1, y0..y1 and the plot box L..R, T..B [pt] they map onto.
struct Axes {
  const Panel& p;
  double x0, x1, y0, y1;
  double L = 0, R = 0, T = 0, B = 0;
  double tx(double v) const {
    return p.logx ? L + (std::log10(v) - std::log10(x0)) / (std::log10(x1) - std::log10(x0)) * (R - L)
                  : L + (v - x0) / (x1 - x0) * (R - L);
  }
  double ty(double v) const {
    return p.logy ? B - (std::log10(v) - std::log10(y0)) / (std::log10(y1) - std::log10(y0)) * (B - T)
                  : B - (v - y0) / (y1 - y0) * (B - T);
  }
  bool drawable(double x, double y) const {
    return std::isfinite(x) && std::isfinite(y) && (!p.logx || x > 0) && (!p.logy || y > 0);
  }
};

// Line widths [pt] and the dash pattern of marker lines and dashed series [pt on, pt off].
constexpr double kFrameLw = 0.6, kGridLw = 0.35, kSeriesLw = 1.0, kTickLen = 2.5, kMarkerR = 1.4;
const double kDash[] = {3, 2};

void draw_ticks_and_grid(cairo_t* cr, const Text& tx, const Axes& a) {
  const Panel& p = a.p;
  cairo_set_line_width(cr, kGridLw);
  const auto xt = axis_ticks(p.logx, a.x0, a.x1), yt = axis_ticks(p.logy, a.y0, a.y1);
  const auto xl = tick_labels(xt, p.logx), yl = tick_labels(yt, p.logy);
  for (std::size_t k = 0; k < xt.size(); ++k) {
    const double x = a.tx(xt[k]);
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, x, a.T), cairo_line_to(cr, x, a.B), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, x, a.B), cairo_line_to(cr, x, a.B + kTickLen), cairo_stroke(cr);
    tx.draw(x, a.B + kTickLen + 1, xl[k], kTickPt, 0.5, 0);
  }
  for (std::size_t k = 0; k < yt.size(); ++k) {
    const double y = a.ty(yt[k]);
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, a.L, y), cairo_line_to(cr, a.R, y), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, a.L - kTickLen, y), cairo_line_to(cr, a.L, y), cairo_stroke(cr);
    tx.draw(a.L - kTickLen - 1.5, y, yl[k], kTickPt, 1, 0.5);
  }
}

std::vector<double> visible_marks(const Axes& a) {
  std::vector<double> v;
  for (double m : a.p.vlines)
    if (m >= a.x0 && m <= a.x1) v.push_back(m);
  return v;
}

// Few marks: dashed lines over the whole height; many: light ticks inside the upper axis.
void draw_vlines(cairo_t* cr, const Axes& a) {
  const auto marks = visible_marks(a);
  const bool full = static_cast<int>(marks.size()) <= kMaxFullMarks;
  cairo_set_source_rgb(cr, full ? 0.35 : 0.55, full ? 0.35 : 0.55, full ? 0.35 : 0.55);
  cairo_set_line_width(cr, full ? 0.6 : 0.5);
  if (full) cairo_set_dash(cr, kDash, 2, 0);
  for (double v : marks) cairo_move_to(cr, a.tx(v), a.T), cairo_line_to(cr, a.tx(v), full ? a.B : a.T + 4), cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
}

// The band of a series (an interval over realisations): a translucent polygon from y_lo up and y_hi back.
void draw_band(cairo_t* cr, const Axes& a, const Series& s) {
  const auto& c = kPalette[s.colour % 8];
  cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.22);
  bool open = false;
  std::size_t first = 0;
  auto close = [&](std::size_t end) {  // one polygon per run of finite points [first, end)
    for (std::size_t k = end; k-- > first;) cairo_line_to(cr, a.tx(s.x[k]), a.ty(s.y_hi[k]));
    cairo_close_path(cr);
    cairo_fill(cr);
    open = false;
  };
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    const bool ok = a.drawable(s.x[k], s.y_lo[k]) && a.drawable(s.x[k], s.y_hi[k]);
    if (!ok) {
      if (open) close(k);
      continue;
    }
    if (!open) cairo_move_to(cr, a.tx(s.x[k]), a.ty(s.y_lo[k])), first = k, open = true;
    else cairo_line_to(cr, a.tx(s.x[k]), a.ty(s.y_lo[k]));
  }
  if (open) close(s.x.size());
}

bool has_band(const Series& s) { return !s.x.empty() && s.y_lo.size() == s.x.size() && s.y_hi.size() == s.x.size(); }

// The polyline a series draws [pt], broken at points it cannot draw (NaN, or <= 0 on a log axis).
std::vector<std::vector<std::pair<double, double>>> polylines(const Axes& a, const Series& s) {
  std::vector<std::vector<std::pair<double, double>>> out(1);
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    if (!a.drawable(s.x[k], s.y[k])) {
      if (!out.back().empty()) out.emplace_back();
      continue;
    }
    const double x = a.tx(s.x[k]), y = a.ty(s.y[k]);
    if (s.style == Series::Step && !out.back().empty()) out.back().push_back({x, out.back().back().second});
    out.back().push_back({x, y});
  }
  return out;
}

void draw_series(cairo_t* cr, const Axes& a, const Series& s) {
  if (has_band(s)) draw_band(cr, a, s);
  const auto& c = kPalette[s.colour % 8];
  cairo_set_source_rgb(cr, c[0], c[1], c[2]);
  cairo_set_line_width(cr, kSeriesLw);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  if (s.dashed) cairo_set_dash(cr, kDash, 2, 0);
  const auto lines = polylines(a, s);
  if (s.style != Series::Points)
    for (const auto& l : lines) {
      for (std::size_t k = 0; k < l.size(); ++k) (k ? cairo_line_to : cairo_move_to)(cr, l[k].first, l[k].second);
      cairo_stroke(cr);
    }
  cairo_set_dash(cr, nullptr, 0, 0);
  if (s.style == Series::Points || s.style == Series::LinePoints)
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!a.drawable(s.x[k], s.y[k])) continue;
      cairo_new_sub_path(cr);
      cairo_arc(cr, a.tx(s.x[k]), a.ty(s.y[k]), kMarkerR, 0, 2 * kPi);
      cairo_fill(cr);
    }
}

// ---- the legend: placed where it covers no data ----

struct Box {
  double x, y, w, h;
  bool inside(double px, double py) const { return px >= x && px <= x + w && py >= y && py <= y + h; }
};

// Whether segment p-q meets the box (an end inside, or a crossing of one of its edges).
bool segment_meets(const Box& b, double px, double py, double qx, double qy) {
  if (b.inside(px, py) || b.inside(qx, qy)) return true;
  auto cross = [](double ax, double ay, double bx, double by, double cx, double cy, double dx, double dy) {
    const double d1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax), d2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax);
    const double d3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx), d4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx);
    return d1 * d2 <= 0 && d3 * d4 <= 0;
  };
  const double X0 = b.x, X1 = b.x + b.w, Y0 = b.y, Y1 = b.y + b.h;
  return cross(px, py, qx, qy, X0, Y0, X1, Y0) || cross(px, py, qx, qy, X1, Y0, X1, Y1) ||
         cross(px, py, qx, qy, X1, Y1, X0, Y1) || cross(px, py, qx, qy, X0, Y1, X0, Y0);
}

// How much of the drawn data a box would cover: segments and points of series and bands, full marks.
int covered(const Axes& a, const Box& b) {
  int n = 0;
  auto path = [&](const std::vector<std::pair<double, double>>& l) {
    for (std::size_t k = 0; k < l.size(); ++k)
      n += k ? segment_meets(b, l[k - 1].first, l[k - 1].second, l[k].first, l[k].second) : b.inside(l[k].first, l[k].second);
  };
  for (const auto& s : a.p.series) {
    for (const auto& l : polylines(a, s)) path(l);
    if (!has_band(s)) continue;
    for (const auto* edge : {&s.y_lo, &s.y_hi}) {
      Series e = s;
      e.y = *edge, e.style = Series::Line;
      for (const auto& l : polylines(a, e)) path(l);
    }
    for (std::size_t k = 0; k < s.x.size(); ++k)  // a box inside a band covers it too
      if (a.drawable(s.x[k], s.y_lo[k]) && a.drawable(s.x[k], s.y_hi[k])) {
        const double x = a.tx(s.x[k]), lo = a.ty(s.y_lo[k]), hi = a.ty(s.y_hi[k]);
        n += x >= b.x && x <= b.x + b.w && std::min(lo, hi) <= b.y + b.h && std::max(lo, hi) >= b.y;
      }
  }
  const auto marks = visible_marks(a);
  if (static_cast<int>(marks.size()) <= kMaxFullMarks)
    for (double m : marks) n += a.tx(m) >= b.x && a.tx(m) <= b.x + b.w;
  return n;
}

constexpr double kLegendSample = 12, kLegendPad = 3;

struct Legend {
  std::vector<const Series*> entries;
  std::vector<double> heights;    // of each entry [pt]: a label may have several lines
  double w = 0, h = 0, line = 0;  // box size and the height of one line [pt]
  double size = kTickPt;          // font size [pt]
};

// The legend at kTickPt, or smaller (down to 6 pt) when that is wider than `max_w` [pt].
Legend measure_legend(const Text& tx, const Panel& p, double max_w) {
  Legend l;
  if (!p.legend) return l;
  for (l.size = kTickPt;; l.size -= 0.5) {
    l.entries.clear(), l.heights.clear(), l.w = l.h = 0;
    l.line = tx.height(l.size);
    for (const auto& s : p.series) {
      if (s.label.empty()) continue;
      const auto t = tx.layout(s.label, l.size);
      l.entries.push_back(&s), l.heights.push_back(t.h), l.w = std::max(l.w, t.w), l.h += t.h;
    }
    l.w += kLegendSample + 3 * kLegendPad, l.h += 2 * kLegendPad;
    if (l.entries.empty() || l.w <= max_w || l.size <= 6) break;
  }
  if (l.entries.empty()) l.w = l.h = 0;
  return l;
}

// The first corner (the preferred one first) where the box covers no data; none: below the axes.
bool place_inside(const Axes& a, const Legend& l, bool bottom_right_first, Box& out) {
  const double m = 3, top = a.T + m + (static_cast<int>(visible_marks(a).size()) > kMaxFullMarks ? 4 : 0);  // below mark ticks
  const Box tl{a.L + m, top, l.w, l.h}, tr{a.R - m - l.w, top, l.w, l.h}, br{a.R - m - l.w, a.B - m - l.h, l.w, l.h},
      bl{a.L + m, a.B - m - l.h, l.w, l.h};
  const std::vector<Box> order = bottom_right_first ? std::vector<Box>{br, tr, tl, bl} : std::vector<Box>{tl, tr, br, bl};
  if (l.w > a.R - a.L - 2 * m || l.h > a.B - a.T - 2 * m) return false;
  for (const Box& b : order)
    if (covered(a, b) == 0) return out = b, true;
  return false;
}

void draw_legend(cairo_t* cr, const Text& tx, const Legend& l, const Box& b) {
  cairo_rectangle(cr, b.x, b.y, b.w, b.h);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.7, 0.7, 0.7);
  cairo_set_line_width(cr, 0.4);
  cairo_stroke(cr);
  double top = b.y + kLegendPad;
  for (std::size_t k = 0; k < l.entries.size(); ++k) {
    const Series* s = l.entries[k];
    const double y = top + 0.5 * l.line;  // the sample at the middle of the entry's first line
    const auto& c = kPalette[s->colour % 8];
    const double x = b.x + kLegendPad;
    if (has_band(*s)) {
      cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.22);
      cairo_rectangle(cr, x, y - 0.3 * l.line, kLegendSample, 0.6 * l.line), cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, kSeriesLw);
    if (s->dashed) cairo_set_dash(cr, kDash, 2, 0);
    if (s->style != Series::Points) cairo_move_to(cr, x, y), cairo_line_to(cr, x + kLegendSample, y), cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    if (s->style == Series::Points || s->style == Series::LinePoints)
      cairo_arc(cr, x + 0.5 * kLegendSample, y, kMarkerR, 0, 2 * kPi), cairo_fill(cr);
    tx.draw(x + kLegendSample + kLegendPad, top, s->label, l.size, 0, 0);
    top += l.heights[k];
  }
}

// ---- panels and figure ----

// An embedded image, scaled to fit under the title and centred; it must print at kFigurePpi or more.
void draw_image(cairo_t* cr, const std::string& png, const Box& area, const std::string& figure) {
  cairo_surface_t* img = cairo_image_surface_create_from_png(png.c_str());
  if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) throw std::runtime_error("cannot read " + png);
  const double iw = cairo_image_surface_get_width(img), ih = cairo_image_surface_get_height(img);
  const double s = std::min(area.w / iw, area.h / ih);  // pt per pixel
  if (72.0 / s < kFigurePpi - 1e-9) {
    cairo_surface_destroy(img);
    throw std::invalid_argument(figure + ": " + png + " (" + std::to_string(static_cast<int>(iw)) + " px wide) would print at " +
                                std::to_string(static_cast<int>(72.0 / s)) + " ppi, below " + std::to_string(static_cast<int>(kFigurePpi)));
  }
  cairo_save(cr);
  cairo_translate(cr, area.x + 0.5 * (area.w - s * iw), area.y);
  cairo_scale(cr, s, s);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

// The plot box of a panel in area (X, Y, W, H) [pt]: room for the title, tick labels and axis labels.
Axes panel_axes(const Text& tx, const Panel& p, const Box& area, double title_h) {
  double x0 = p.xmin, x1 = p.xmax, y0 = p.ymin, y1 = p.ymax;
  if (x0 == x1) auto_range(p, true, x0, x1);
  if (y0 == y1) auto_range(p, false, y0, y1);
  Axes a{p, x0, x1, y0, y1};
  double wy = 0;
  for (const auto& l : tick_labels(axis_ticks(p.logy, y0, y1), p.logy)) wy = std::max(wy, tx.width(l, kTickPt));
  const auto xl = tick_labels(axis_ticks(p.logx, x0, x1), p.logx);
  const double label_h = tx.height(kLabelPt), tick_h = tx.height(kTickPt);
  a.L = area.x + (p.ylabel.empty() ? 0 : label_h + 2) + wy + kTickLen + 3;
  a.R = area.x + area.w - std::max(4.0, xl.empty() ? 0 : 0.5 * tx.width(xl.back(), kTickPt) + 1);
  a.T = area.y + title_h + 0.5 * tick_h + 1;
  a.B = area.y + area.h - kTickLen - 1 - tick_h - (p.xlabel.empty() ? 0 : label_h + 1) - 1;
  return a;
}

// Where a panel's legend goes: inside the axes (the box), or below them, the axes giving up `reserve` [pt]
// of their height (at least the row's `row_reserve`, so that the panels of a row keep one bottom).
struct LegendPlace {
  Legend legend;
  Box box{};
  double reserve = 0;
};

LegendPlace place_legend(const Text& tx, const Panel& p, const Box& area, double title_h, double row_reserve) {
  LegendPlace lp;
  Axes a = panel_axes(tx, p, area, title_h);
  lp.legend = measure_legend(tx, p, area.x + area.w - a.L);  // below the axes it starts at their left
  lp.reserve = row_reserve;
  a.B -= lp.reserve;
  if (lp.legend.entries.empty() || place_inside(a, lp.legend, p.legend_bottom_right, lp.box)) return lp;
  lp.reserve = std::max(row_reserve, lp.legend.h + 4);
  lp.box = {a.L, area.y + area.h - lp.legend.h - 0.5, std::min(lp.legend.w, area.x + area.w - a.L), lp.legend.h};
  return lp;
}

void draw_axes_panel(cairo_t* cr, const Text& tx, const Panel& p, const Box& area, double title_h, double row_reserve) {
  Axes a = panel_axes(tx, p, area, title_h);
  const LegendPlace lp = place_legend(tx, p, area, title_h, row_reserve);
  const Legend& leg = lp.legend;
  const Box& lb = lp.box;
  a.B -= lp.reserve;
  cairo_set_line_width(cr, kGridLw);
  draw_ticks_and_grid(cr, tx, a);
  const double tick_h = tx.height(kTickPt);
  tx.draw(0.5 * (a.L + a.R), a.B + kTickLen + 1 + tick_h + 1, p.xlabel, kLabelPt, 0.5, 0);
  tx.draw(area.x, 0.5 * (a.T + a.B), p.ylabel, kLabelPt, 0.5, 0, -kPi / 2);
  cairo_save(cr);
  cairo_rectangle(cr, a.L, a.T, a.R - a.L, a.B - a.T);
  cairo_clip(cr);
  draw_vlines(cr, a);
  for (const auto& s : p.series) draw_series(cr, a, s);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, kFrameLw);
  cairo_rectangle(cr, a.L, a.T, a.R - a.L, a.B - a.T);
  cairo_stroke(cr);
  if (!leg.entries.empty()) draw_legend(cr, tx, leg, lb);
}

double title_height(const Text& tx, const Panel& p, const Box& area, double& size) {
  size = kLabelPt;  // a title wider than its panel is set smaller, down to 6 pt
  while (size > 6 && tx.width(p.title, size) > area.w - 1) size -= 0.5;
  return p.title.empty() ? 0 : tx.layout(p.title, size).h + 1;  // one or more lines
}

void draw_panel(cairo_t* cr, const Text& tx, const Panel& p, const Box& area, double row_reserve) {
  double size = kLabelPt;
  const double title_h = title_height(tx, p, area, size);
  tx.draw(area.x + 1, area.y, p.title, size, 0, 0);
  if (!p.image_png.empty()) return draw_image(cr, p.image_png, {area.x, area.y + title_h, area.w, area.h - title_h}, tx.figure);
  draw_axes_panel(cr, tx, p, area, title_h, row_reserve);
}

double width_pt(const Figure& f) { return f.width_cm * kPtPerCm; }
double height_pt(const Figure& f) { return f.height_cm * kPtPerCm; }

void draw(cairo_t* cr, const Text& tx, const Figure& f) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double pw = width_pt(f) / f.cols, ph = height_pt(f) / f.rows, m = 2;  // m: margin of each panel [pt]
  auto area = [&](std::size_t k) {
    const double X = static_cast<double>(k % f.cols) * pw, Y = static_cast<double>(k / f.cols) * ph;
    return Box{X + m, Y + m, pw - 2 * m, ph - 2 * m};
  };
  std::vector<double> row_reserve(f.rows + 1, 0);  // the largest legend below the axes in each row
  for (std::size_t k = 0; k < f.panels.size(); ++k) {
    const Panel& p = f.panels[k];
    if (!p.image_png.empty()) continue;
    double size = kLabelPt;
    const double r = place_legend(tx, p, area(k), title_height(tx, p, area(k), size), 0).reserve;
    auto& rr = row_reserve[std::min<std::size_t>(k / f.cols, f.rows)];
    rr = std::max(rr, r);
  }
  for (std::size_t k = 0; k < f.panels.size(); ++k)
    draw_panel(cr, tx, f.panels[k], area(k), row_reserve[std::min<std::size_t>(k / f.cols, f.rows)]);
}

cairo_status_t append(void* closure, const unsigned char* data, unsigned int len) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), len);
  return CAIRO_STATUS_SUCCESS;
}

// A length of the SVG [pt] to 0.001 pt (no binary tails such as 4.8999999999999995).
std::string svg_num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  std::string s = b;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

// Pango markup as SVG character data: <sub>/<sup> as smaller tspans shifted by dy; entities kept.
std::string svg_markup(const std::string& m, double size) {
  std::ostringstream o;
  double back = 0;  // the shift the text after a sub/superscript takes back [pt]
  std::size_t k = 0;
  while (k < m.size()) {
    if (m.compare(k, 5, "<sub>") == 0 || m.compare(k, 5, "<sup>") == 0) {
      const bool sub = m[k + 3] == 'b';
      const std::size_t e = m.find(sub ? "</sub>" : "</sup>", k);
      const double shift = (sub ? kSubShift : -kSupShift) * size;  // SVG's y grows downwards
      o << "<tspan font-size=\"" << svg_num(kScriptScale * size) << "\" dy=\"" << svg_num(shift + back) << "\">" << m.substr(k + 5, e - k - 5)
        << "</tspan>";
      back = -shift;
      k = e == std::string::npos ? m.size() : e + 6;
      continue;
    }
    std::size_t e = std::min(m.find("<sub>", k), m.find("<sup>", k));
    if (e == std::string::npos) e = m.size();
    if (back != 0) o << "<tspan dy=\"" << svg_num(back) << "\">" << m.substr(k, e - k) << "</tspan>", back = 0;
    else o << m.substr(k, e - k);
    k = e;
  }
  return o.str();
}

// cairo's SVG with the recorded text as <text> elements (editable, font named) and the caption as <desc>.
std::string svg_with_text(std::string svg, const std::vector<SvgText>& texts, const std::string& caption) {
  std::ostringstream t;
  t << "<g font-family=\"DejaVu Sans\" fill=\"#000000\">\n";
  for (const auto& s : texts) {
    t << "<text x=\"" << svg_num(s.x) << "\" y=\"" << svg_num(s.y) << "\" font-size=\"" << svg_num(s.size) << "\"";
    if (s.angle_deg != 0) t << " transform=\"rotate(" << svg_num(s.angle_deg) << ' ' << svg_num(s.x) << ' ' << svg_num(s.y) << ")\"";
    t << ">" << svg_markup(s.markup, s.size) << "</text>\n";
  }
  t << "</g>\n";
  const std::size_t end = svg.rfind("</svg>");
  if (end == std::string::npos) throw std::runtime_error("cairo wrote an SVG without </svg>");
  svg.insert(end, t.str());
  const std::size_t open = svg.find('>', svg.find("<svg"));
  if (!caption.empty() && open != std::string::npos) svg.insert(open + 1, "\n<desc>" + markup_escape(caption) + "</desc>");
  return svg;
}

}  // namespace

int figure_width_px(const Figure& f) { return static_cast<int>(std::lround(f.width_cm / 2.54 * kFigurePpi)); }
int figure_height_px(const Figure& f) { return static_cast<int>(std::lround(f.height_cm / 2.54 * kFigurePpi)); }

namespace {
// cairo objects freed however the drawing ends (a refused label throws in the middle of it).
using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;
}  // namespace

void write_figure(const Figure& f, const fs::path& stem) {
  const auto lock = text_lock();  // one Pango context for every figure and the renderer's overlays
  const std::string name = stem.filename().string();
  std::string png, svg, pdf;
  {
    Surface s(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, figure_width_px(f), figure_height_px(f)), cairo_surface_destroy);
    {
      Context cr(cairo_create(s.get()), cairo_destroy);
      cairo_scale(cr.get(), kFigurePpi / 72, kFigurePpi / 72);
      draw(cr.get(), Text{cr.get(), nullptr, name}, f);
    }
    cairo_surface_write_to_png_stream(s.get(), append, &png);
  }
  {
    Surface s(cairo_svg_surface_create_for_stream(append, &svg, width_pt(f), height_pt(f)), cairo_surface_destroy);
    std::vector<SvgText> texts;
    {
      Context cr(cairo_create(s.get()), cairo_destroy);
      draw(cr.get(), Text{cr.get(), &texts, name}, f);
    }
    cairo_surface_finish(s.get());
    svg = svg_with_text(svg, texts, f.caption);
  }
  // PDF, one page of the stated size in points, DejaVu Sans embedded as a subset, text as text. A fixed
  // creation date, so that the bytes do not depend on the day.
  {
    Surface s(cairo_pdf_surface_create_for_stream(append, &pdf, width_pt(f), height_pt(f)), cairo_surface_destroy);
    cairo_pdf_surface_set_metadata(s.get(), CAIRO_PDF_METADATA_CREATOR, "millviz");
    cairo_pdf_surface_set_metadata(s.get(), CAIRO_PDF_METADATA_CREATE_DATE, "2020-01-01T00:00:00Z");
    if (!f.caption.empty()) cairo_pdf_surface_set_metadata(s.get(), CAIRO_PDF_METADATA_SUBJECT, f.caption.c_str());
    {
      Context cr(cairo_create(s.get()), cairo_destroy);
      draw(cr.get(), Text{cr.get(), nullptr, name}, f);
    }
    cairo_surface_finish(s.get());
    const cairo_status_t st = cairo_surface_status(s.get());
    if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(stem.string() + ".pdf: cairo: " + cairo_status_to_string(st));
  }
  fs::path p = stem, q = stem, r = stem;
  write_file_atomic(p.replace_extension(".png"), png);
  write_file_atomic(q.replace_extension(".svg"), svg);
  write_file_atomic(r.replace_extension(".pdf"), pdf);
}

}  // namespace millviz
