#include "overlay.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "colormap.h"
#include "text.h"

namespace millviz {

double scale_bar_length_m(double px_per_m, int width_px) {
  if (!(px_per_m > 0)) return 0;
  const double max_m = width_px / 6.0 / px_per_m;
  double best = 0;
  for (int e = -6; e <= 1; ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, e);
      if (v <= max_m) best = v;
    }
  return best;
}

namespace {

const double kInk[3] = {0.92, 0.93, 0.95};  // text and lines on the dark background

void show(cairo_t* cr, double x, double y, const std::string& m, double size, double ax, double ay) {
  const TextLayout l = text_layout(cr, m, size, "the renderer's overlay");
  cairo_move_to(cr, x - ax * l.w, y - ay * l.h);
  pango_cairo_show_layout(cr, l.layout.get());
}

// The colour bar: the map's gradient from α = 0 (bottom) to 1 (top), a frame, ticks outside on the right.
void colour_bar(cairo_t* cr, int W, int H, double s) {
  const double bw = 14 * s, bh = std::min(0.45 * H * std::sqrt(s * 720.0 / H), 0.7 * H), bx = W - 70 * s - bw, by = 0.5 * (H - bh);
  cairo_pattern_t* g = cairo_pattern_create_linear(0, by + bh, 0, by);
  const auto& stops = conversion_colour_stops();
  for (std::size_t k = 0; k < stops.size(); ++k)
    cairo_pattern_add_color_stop_rgb(g, static_cast<double>(k) / (stops.size() - 1), stops[k].r / 255.0, stops[k].g / 255.0,
                                     stops[k].b / 255.0);
  cairo_rectangle(cr, bx, by, bw, bh);
  cairo_set_source(cr, g);
  cairo_fill(cr);
  cairo_pattern_destroy(g);
  cairo_set_source_rgb(cr, kInk[0], kInk[1], kInk[2]);
  cairo_set_line_width(cr, 1.2 * s);
  cairo_rectangle(cr, bx, by, bw, bh);
  cairo_stroke(cr);
  const char* labels[] = {"0", "0.25", "0.5", "0.75", "1"};
  for (int k = 0; k <= 4; ++k) {
    const double y = by + bh * (1 - k / 4.0);
    cairo_move_to(cr, bx + bw, y), cairo_line_to(cr, bx + bw + 5 * s, y), cairo_stroke(cr);
    show(cr, bx + bw + 8 * s, y, labels[k], 15 * s, 0, 0.5);
  }
  show(cr, bx + 0.5 * bw, by - 6 * s, "\u03b1", 20 * s, 0.5, 1);
}

void scale_bar(cairo_t* cr, int W, int H, double s, double px_per_m) {
  const double len = scale_bar_length_m(px_per_m, W);
  if (len <= 0) return;
  const double x = 24 * s, y = H - 24 * s, w = len * px_per_m;
  cairo_rectangle(cr, x, y - 2 * s, w, 4 * s);
  cairo_fill(cr);
  char b[32];
  if (len >= 1e-3) std::snprintf(b, sizeof b, "%g mm", len * 1e3);
  else std::snprintf(b, sizeof b, "%g \u00b5m", len * 1e6);
  show(cr, x + 0.5 * w, y - 6 * s, b, 15 * s, 0.5, 1);
}

// Premultiplied ARGB (cairo's, native-endian words) over opaque RGBA bytes, in integers.
void composite(const unsigned char* src, int stride, std::vector<std::uint8_t>& rgba, int W, int H) {
  for (int y = 0; y < H; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(src + static_cast<std::size_t>(y) * stride);
    for (int x = 0; x < W; ++x) {
      const std::uint32_t p = row[x];
      const unsigned a = p >> 24;
      if (a == 0) continue;
      std::uint8_t* d = &rgba[(static_cast<std::size_t>(y) * W + x) * 4];
      const unsigned c[3] = {(p >> 16) & 255u, (p >> 8) & 255u, p & 255u};
      for (int k = 0; k < 3; ++k) d[k] = static_cast<std::uint8_t>(c[k] + (d[k] * (255u - a) + 127u) / 255u);
      d[3] = 255;
    }
  }
}

}  // namespace

void draw_overlay(std::vector<std::uint8_t>& rgba, int W, int H, const OverlayInfo& info) {
  const auto lock = text_lock();
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
  cairo_t* cr = cairo_create(surf);
  const double s = H / 720.0 * info.text_scale;  // sizes below are for a 720-pixel-high frame
  cairo_set_source_rgb(cr, kInk[0], kInk[1], kInk[2]);
  colour_bar(cr, W, H, s);
  cairo_set_source_rgb(cr, kInk[0], kInk[1], kInk[2]);
  scale_bar(cr, W, H, s, info.px_per_m);
  char line[128];
  if (!info.show_time) line[0] = 0;
  else if (info.period_s > 0) std::snprintf(line, sizeof line, "t = %.4f s    swing phase t/T = %.3f", info.t_s, info.t_s / info.period_s);
  else std::snprintf(line, sizeof line, "t = %.4f s", info.t_s);
  if (line[0]) show(cr, 16 * s, 12 * s, line, 20 * s, 0, 0);
  cairo_destroy(cr);
  cairo_surface_flush(surf);
  composite(cairo_image_surface_get_data(surf), cairo_image_surface_get_stride(surf), rgba, W, H);
  cairo_surface_destroy(surf);
}

}  // namespace millviz
