// The renderer's 2-D overlay, drawn with cairo and Pango onto the read-back frame (docs/outputs.md "Video
// and stills"): the conversion-degree colour bar with ticks outside it and "α" above it, the simulated
// time and swing phase, and a scale bar valid in the plane through the vial's centre facing the camera.
// On the CPU, so that the OSMesa and EGL frames stay byte-identical.
#pragma once

#include <cstdint>
#include <vector>

namespace millviz {

struct OverlayInfo {
  double t_s = 0;             // simulated time [s]
  double period_s = 0;        // swing period [s] (0: no phase shown)
  double px_per_m = 0;        // image scale in the plane through the vial's centre [px/m] (0: no scale bar)
  double text_scale = 1;      // sizes against a 720-pixel-high frame's (text 15-20 px); > 1 for a small print
  bool show_time = true;      // the time and phase line
};

// The scale bar's length [m]: the largest of 1, 2, 5 mm x 10^k that is at most a sixth of the width.
double scale_bar_length_m(double px_per_m, int width_px);

// Draws the overlay over `rgba` (width*height*4 bytes, rows top to bottom, opaque), leaving it opaque.
void draw_overlay(std::vector<std::uint8_t>& rgba, int width, int height, const OverlayInfo& info);

}  // namespace millviz
