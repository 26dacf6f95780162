#include "plot.h"
#include "constants.h"

#include <cairo-ft.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "io.h"

namespace millviz {

namespace fs = std::filesystem;

const fs::path& figure_font_path() {
  static const fs::path p = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  if (!fs::exists(p))
    throw std::runtime_error(p.string() + " not found: install fonts-dejavu-core (scripts/install-deps.sh)");
  return p;
}

namespace {

// Colour-blind-safe palette (Okabe and Ito 2008).
const double kPalette[][3] = {{0.000, 0.447, 0.698}, {0.835, 0.369, 0.000}, {0.000, 0.620, 0.451},
                              {0.800, 0.475, 0.655}, {0.902, 0.624, 0.000}, {0.337, 0.706, 0.914},
                              {0.941, 0.894, 0.259}, {0.0, 0.0, 0.0}};

struct Font {
  FT_Library lib = nullptr;
  FT_Face face = nullptr;
  cairo_font_face_t* cf = nullptr;
  Font() {
    if (FT_Init_FreeType(&lib)) throw std::runtime_error("FreeType initialisation failed");
    if (FT_New_Face(lib, figure_font_path().c_str(), 0, &face))
      throw std::runtime_error("cannot load " + figure_font_path().string());
    cf = cairo_ft_font_face_create_for_ft_face(face, 0);
  }
  ~Font() {
    cairo_font_face_destroy(cf);
    FT_Done_Face(face);
    FT_Done_FreeType(lib);
  }
};

Font& font() {
  static Font f;
  return f;
}

void set_font(cairo_t* cr, double size) {
  cairo_set_font_face(cr, font().cf);
  cairo_set_font_size(cr, size);
  cairo_font_options_t* o = cairo_font_options_create();
  cairo_font_options_set_antialias(o, CAIRO_ANTIALIAS_GRAY);
  cairo_font_options_set_hint_style(o, CAIRO_HINT_STYLE_NONE);
  cairo_font_options_set_hint_metrics(o, CAIRO_HINT_METRICS_OFF);
  cairo_set_font_options(cr, o);
  cairo_font_options_destroy(o);
}

// Text anchored at (x, y): ax, ay in {0, 0.5, 1} (left/centre/right, top/middle/baseline-ish bottom).
void text(cairo_t* cr, double x, double y, const std::string& s, double ax, double ay, double angle = 0) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -ax * e.width - e.x_bearing, -ay * e.height - e.y_bearing);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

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

std::string tick_label(double v, bool log) {
  char b[32];
  if (log) {
    const double e = std::log10(v);
    if (std::abs(e - std::round(e)) < 1e-9) {
      std::snprintf(b, sizeof b, "1e%d", static_cast<int>(std::round(e)));
      return b;
    }
  }
  std::snprintf(b, sizeof b, "%g", v);
  return b;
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
  if (x_axis ? p.logx : p.logy) {
    lo = std::pow(10.0, std::floor(std::log10(lo)));
    hi = std::pow(10.0, std::ceil(std::log10(hi)));
  } else if (!x_axis) {
    const double m = 0.05 * (hi - lo);
    lo -= m, hi += m;
  }
}

// Dash pattern of vertical marker lines and dashed series [px on, px off].
const double kDash[] = {5, 4};

// An embedded image, scaled to fit under the title and centred horizontally.
void draw_image(cairo_t* cr, const std::string& png, double X, double Y, double W, double H, double fs) {
  cairo_surface_t* img = cairo_image_surface_create_from_png(png.c_str());
  if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) throw std::runtime_error("cannot read " + png);
  const double iw = cairo_image_surface_get_width(img), ih = cairo_image_surface_get_height(img);
  const double top = Y + fs * 2, s = std::min(W / iw, (H - fs * 2.5) / ih);
  cairo_save(cr);
  cairo_translate(cr, X + 0.5 * (W - s * iw), top);
  cairo_scale(cr, s, s);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

// One panel's axes: the data ranges x0..x1, y0..y1 and the plot box L..R, T..B [px] they map onto.
struct Axes {
  const Panel& p;
  double x0, x1, y0, y1;
  double L, R, T, B;
  double tx(double v) const {
    return p.logx ? L + (std::log10(v) - std::log10(x0)) / (std::log10(x1) - std::log10(x0)) * (R - L)
                  : L + (v - x0) / (x1 - x0) * (R - L);
  }
  double ty(double v) const {
    return p.logy ? B - (std::log10(v) - std::log10(y0)) / (std::log10(y1) - std::log10(y0)) * (B - T)
                  : B - (v - y0) / (y1 - y0) * (B - T);
  }
};

std::vector<double> axis_ticks(bool log, double lo, double hi) {
  if (!log) return nice_ticks(lo, hi, 6);
  std::vector<double> t;
  for (double e = std::ceil(std::log10(lo) - 1e-9); e <= std::log10(hi) + 1e-9 && t.size() < 40; e += 1) t.push_back(std::pow(10.0, e));
  return t;
}

void draw_ticks_and_grid(cairo_t* cr, const Axes& a) {
  const Panel& p = a.p;
  for (double v : axis_ticks(p.logx, a.x0, a.x1)) {
    const double x = a.tx(v);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, x, a.T), cairo_line_to(cr, x, a.B), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, x, a.B), cairo_line_to(cr, x, a.B + 5), cairo_stroke(cr);
    text(cr, x, a.B + 8, tick_label(v, p.logx), 0.5, 0);
  }
  for (double v : axis_ticks(p.logy, a.y0, a.y1)) {
    const double y = a.ty(v);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, a.L, y), cairo_line_to(cr, a.R, y), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, a.L - 5, y), cairo_line_to(cr, a.L, y), cairo_stroke(cr);
    text(cr, a.L - 8, y, tick_label(v, p.logy), 1, 0.5);
  }
}

void draw_vlines(cairo_t* cr, const Axes& a) {
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  for (double v : a.p.vlines) {
    if (v < a.x0 || v > a.x1) continue;
    cairo_set_dash(cr, kDash, 2, 0);
    cairo_move_to(cr, a.tx(v), a.T), cairo_line_to(cr, a.tx(v), a.B), cairo_stroke(cr);
  }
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
    const bool ok = std::isfinite(s.x[k]) && std::isfinite(s.y_lo[k]) && std::isfinite(s.y_hi[k]);
    if (!ok) {
      if (open) close(k);
      continue;
    }
    if (!open) cairo_move_to(cr, a.tx(s.x[k]), a.ty(s.y_lo[k])), first = k, open = true;
    else cairo_line_to(cr, a.tx(s.x[k]), a.ty(s.y_lo[k]));
  }
  if (open) close(s.x.size());
}

void draw_series(cairo_t* cr, const Axes& a, const Series& s) {
  const Panel& p = a.p;
  if (s.y_lo.size() == s.x.size() && s.y_hi.size() == s.x.size() && !s.x.empty()) draw_band(cr, a, s);
  const auto& c = kPalette[s.colour % 8];
  cairo_set_source_rgb(cr, c[0], c[1], c[2]);
  cairo_set_line_width(cr, 1.8);
  if (s.dashed) cairo_set_dash(cr, kDash, 2, 0);
  bool pen = false;
  double prev_y = 0;
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k]) || (p.logx && s.x[k] <= 0) || (p.logy && s.y[k] <= 0)) {
      pen = false;
      continue;
    }
    const double x = a.tx(s.x[k]), y = a.ty(s.y[k]);
    if (s.style == Series::Points) continue;
    if (!pen) cairo_move_to(cr, x, y);
    else if (s.style == Series::Step) cairo_line_to(cr, x, prev_y), cairo_line_to(cr, x, y);
    else cairo_line_to(cr, x, y);
    pen = true;
    prev_y = y;
  }
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  if (s.style == Series::Points || s.style == Series::LinePoints)
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k]) || (p.logx && s.x[k] <= 0) || (p.logy && s.y[k] <= 0)) continue;
      cairo_arc(cr, a.tx(s.x[k]), a.ty(s.y[k]), 3.2, 0, 2 * kPi);
      cairo_fill(cr);
    }
}

void draw_legend(cairo_t* cr, const Axes& a, double fs) {
  const Panel& p = a.p;
  set_font(cr, fs * 0.85);
  int n = 0;
  double wmax = 0;
  for (const auto& s : p.series) {
    if (s.label.empty()) continue;
    cairo_text_extents_t e;
    cairo_text_extents(cr, s.label.c_str(), &e);
    wmax = std::max(wmax, e.width);
    ++n;
  }
  double ly = p.legend_bottom_right ? a.B - fs * 0.9 - (n - 1) * fs * 1.25 : a.T + fs * 0.9;
  const double lx = p.legend_bottom_right ? a.R - wmax - 50 : a.L + 10;
  for (const auto& s : p.series) {
    if (s.label.empty()) continue;
    const auto& c = kPalette[s.colour % 8];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 2.0);
    if (s.dashed) cairo_set_dash(cr, kDash, 2, 0);
    cairo_move_to(cr, lx, ly), cairo_line_to(cr, lx + 24, ly), cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, lx + 30, ly, s.label, 0, 0.5);
    ly += fs * 1.25;
  }
}

void draw_panel(cairo_t* cr, const Panel& p, double X, double Y, double W, double H) {
  const double fs = std::max(11.0, H / 26);
  set_font(cr, fs * 1.05);
  cairo_set_source_rgb(cr, 0, 0, 0);
  if (!p.title.empty()) text(cr, X + 8, Y + 6, p.title, 0, 0);
  if (!p.image_png.empty()) {
    draw_image(cr, p.image_png, X, Y, W, H, fs);
    return;
  }
  double x0 = p.xmin, x1 = p.xmax, y0 = p.ymin, y1 = p.ymax;
  if (x0 == x1) auto_range(p, true, x0, x1);
  if (y0 == y1) auto_range(p, false, y0, y1);
  const Axes a{p, x0, x1, y0, y1, X + fs * 5.2, X + W - fs * 1.0, Y + fs * 2.4, Y + H - fs * 3.6};
  const double L = a.L, R = a.R, T = a.T, B = a.B;
  set_font(cr, fs * 0.9);
  cairo_set_line_width(cr, 1.0);
  // ticks and grid
  draw_ticks_and_grid(cr, a);
  set_font(cr, fs);
  text(cr, 0.5 * (L + R), B + fs * 2.2, p.xlabel, 0.5, 0);
  text(cr, X + fs * 0.6, 0.5 * (T + B), p.ylabel, 0.5, 0, -kPi / 2);
  cairo_save(cr);
  cairo_rectangle(cr, L, T, R - L, B - T);
  cairo_clip(cr);
  draw_vlines(cr, a);
  for (const auto& s : p.series) draw_series(cr, a, s);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.2);
  cairo_rectangle(cr, L, T, R - L, B - T);
  cairo_stroke(cr);
  // legend, top left inside the axes
  if (p.legend) draw_legend(cr, a, fs);
}

void draw(cairo_t* cr, const Figure& f) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double cap_h = f.caption.empty() ? 0 : std::max(28.0, f.height_px * 0.06);
  const double pw = static_cast<double>(f.width_px) / f.cols, ph = (f.height_px - cap_h) / f.rows;
  for (std::size_t k = 0; k < f.panels.size(); ++k)
    draw_panel(cr, f.panels[k], static_cast<double>(k % f.cols) * pw, static_cast<double>(k / f.cols) * ph, pw, ph);
  if (!f.caption.empty()) {
    set_font(cr, std::max(11.0, cap_h * 0.38));
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    text(cr, 12, f.height_px - cap_h * 0.5, f.caption, 0, 0.5);
  }
}

cairo_status_t append(void* closure, const unsigned char* data, unsigned int len) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), len);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

void write_figure(const Figure& f, const fs::path& stem) {
  std::string png, svg;
  {
    cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, f.width_px, f.height_px);
    cairo_t* cr = cairo_create(s);
    draw(cr, f);
    cairo_destroy(cr);
    cairo_surface_write_to_png_stream(s, append, &png);
    cairo_surface_destroy(s);
  }
  {
    cairo_surface_t* s = cairo_svg_surface_create_for_stream(append, &svg, f.width_px, f.height_px);
    cairo_t* cr = cairo_create(s);
    draw(cr, f);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    cairo_surface_destroy(s);
  }
  // PDF, one page of width_px x height_px points (as the SVG, whose units cairo writes in points), the same
  // font embedded as a subset. A fixed creation date, so that the bytes do not depend on the day.
  std::string pdf;
  {
    cairo_surface_t* s = cairo_pdf_surface_create_for_stream(append, &pdf, f.width_px, f.height_px);
    cairo_pdf_surface_set_metadata(s, CAIRO_PDF_METADATA_CREATOR, "millviz");
    cairo_pdf_surface_set_metadata(s, CAIRO_PDF_METADATA_CREATE_DATE, "2020-01-01T00:00:00Z");
    cairo_t* cr = cairo_create(s);
    draw(cr, f);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    const cairo_status_t st = cairo_surface_status(s);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(stem.string() + ".pdf: cairo: " + cairo_status_to_string(st));
  }
  fs::path p = stem, q = stem, r = stem;
  write_file_atomic(p.replace_extension(".png"), png);
  write_file_atomic(q.replace_extension(".svg"), svg);
  write_file_atomic(r.replace_extension(".pdf"), pdf);
}

}  // namespace millviz
