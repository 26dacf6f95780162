#include "text.h"

#include <fontconfig/fontconfig.h>
#include <pango/pangofc-fontmap.h>

#include <cmath>
#include <stdexcept>

namespace millviz {

namespace fs = std::filesystem;

const fs::path& figure_font_path() {
  static const fs::path p = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  if (!fs::exists(p))
    throw std::runtime_error(p.string() + " not found: install fonts-dejavu-core (scripts/install-deps.sh)");
  return p;
}

std::string markup_escape(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '&' ? "&amp;" : c == '<' ? "&lt;" : c == '>' ? "&gt;" : std::string(1, c);
  return o;
}

namespace {

struct Fonts {
  PangoFontMap* map = nullptr;
  PangoContext* ctx = nullptr;
  cairo_font_options_t* options = nullptr;
  Fonts() {
    FcConfig* cfg = FcConfigCreate();
    if (!cfg || !FcConfigAppFontAddFile(cfg, reinterpret_cast<const FcChar8*>(figure_font_path().c_str())))
      throw std::runtime_error("fontconfig cannot load " + figure_font_path().string());
    map = pango_cairo_font_map_new_for_font_type(CAIRO_FONT_TYPE_FT);
    if (!map) throw std::runtime_error("Pango has no cairo font map for FreeType fonts");
    pango_fc_font_map_set_config(PANGO_FC_FONT_MAP(map), cfg);
    FcConfigDestroy(cfg);  // the font map holds its own reference
    ctx = pango_font_map_create_context(map);
    options = cairo_font_options_create();
    cairo_font_options_set_antialias(options, CAIRO_ANTIALIAS_GRAY);
    cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_OFF);
    pango_cairo_context_set_font_options(ctx, options);
    pango_cairo_context_set_resolution(ctx, 72);
    pango_context_set_round_glyph_positions(ctx, FALSE);
  }
  ~Fonts() {
    cairo_font_options_destroy(options);
    g_object_unref(ctx);
    g_object_unref(map);
  }
};

Fonts& fonts() {
  static Fonts f;
  return f;
}

// <sub>/<sup> as explicit spans: Pango's own scale them from font metrics, not from an absolute size.
std::string spans(const std::string& m, double size) {
  std::string o = m;
  const auto pu = [](double v) { return std::to_string(static_cast<long>(std::lround(v * PANGO_SCALE))); };
  for (const auto& [tag, rise] : {std::pair<std::string, double>{"sub", -kSubShift}, {"sup", kSupShift}}) {
    const std::string open = "<span size=\"" + pu(kScriptScale * size) + "\" rise=\"" + pu(rise * size) + "\">";
    for (std::size_t k; (k = o.find("<" + tag + ">")) != std::string::npos;) o.replace(k, 5, open);
    for (std::size_t k; (k = o.find("</" + tag + ">")) != std::string::npos;) o.replace(k, 6, "</span>");
  }
  return o;
}

}  // namespace

std::unique_lock<std::mutex> text_lock() {
  static std::mutex m;
  return std::unique_lock<std::mutex>(m);
}

TextLayout text_layout(cairo_t* cr, const std::string& text, double size, const std::string& what) {
  const std::string markup = spans(text, size);
  GError* err = nullptr;
  if (!pango_parse_markup(markup.c_str(), -1, 0, nullptr, nullptr, nullptr, &err)) {
    const std::string why = err ? err->message : "invalid markup";
    if (err) g_error_free(err);
    throw std::invalid_argument(what + ": text \"" + text + "\" is not valid Pango markup (" + why + "); escape &, < and >");
  }
  pango_cairo_update_context(cr, fonts().ctx);
  TextLayout l;
  l.layout.reset(pango_layout_new(fonts().ctx));
  PangoFontDescription* d = pango_font_description_from_string("DejaVu Sans");
  pango_font_description_set_absolute_size(d, size * PANGO_SCALE);
  pango_layout_set_font_description(l.layout.get(), d);
  pango_font_description_free(d);
  pango_layout_set_markup(l.layout.get(), markup.c_str(), -1);
  PangoRectangle ink, logical;
  pango_layout_get_extents(l.layout.get(), &ink, &logical);
  l.w = static_cast<double>(logical.width) / PANGO_SCALE, l.h = static_cast<double>(logical.height) / PANGO_SCALE;
  l.baseline = static_cast<double>(pango_layout_get_baseline(l.layout.get())) / PANGO_SCALE;
  return l;
}

}  // namespace millviz
