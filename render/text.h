// Text set with Pango on cairo (docs/figures.md "How they are drawn"): Pango markup in DejaVu Sans from a
// fontconfig configuration that holds only that file, with fixed font options (grey antialiasing, no
// hinting, unrounded glyph positions, 72 user units per inch), so the pixels and the layout do not
// depend on the machine's fonts. Shared by the figures and the renderer's overlay. One Pango context for
// the process: hold text_lock() while using it.
#pragma once

#include <cairo.h>
#include <pango/pangocairo.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

namespace millviz {

// Font file used for every text; throws when it is missing (package fonts-dejavu-core).
const std::filesystem::path& figure_font_path();

// Markup-escaped plain text (&, <, >), for run names and other text that is not markup.
std::string markup_escape(const std::string& s);

// The lock of the one Pango context.
std::unique_lock<std::mutex> text_lock();

struct TextLayout {
  std::unique_ptr<PangoLayout, void (*)(void*)> layout{nullptr, g_object_unref};
  double w = 0, h = 0, baseline = 0;  // logical extents and the first baseline below the top [user units]
};

// Sub- and superscripts: kScriptScale of the size, shifted by kSubShift of it down or kSupShift up
// (text_layout's spans, and the figures' SVG <tspan>s).
constexpr double kScriptScale = 0.7, kSubShift = 0.22, kSupShift = 0.38;

// `markup` laid out at `size` user units for drawing on `cr`; <sub> and <sup> as spans of kScriptScale. Throws std::invalid_argument naming `what` when the markup
// does not parse.
TextLayout text_layout(cairo_t* cr, const std::string& markup, double size, const std::string& what);

}  // namespace millviz
