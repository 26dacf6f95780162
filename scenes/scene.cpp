#include "scene.h"
#include "constants.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "hash.h"

namespace millviz {

const char* pair_class_name(PairClass c) {
  switch (c) {
    case PairClass::BallWall: return "ball-wall";
    case PairClass::ParticleWall: return "particle-wall";
    case PairClass::ParticleParticle: return "particle-particle";
    case PairClass::ParticleBall: return "particle-ball";
  }
  return "?";
}

const char* wall_scheme_name(WallScheme s) { return s == WallScheme::Exact ? "exact" : "explicit"; }

double Scene::effective_mass_kg(PairClass c) const {
  const double m = particle_mass_kg, M = ball_mass_kg;
  switch (c) {
    case PairClass::BallWall: return M;              // wall has infinite mass
    case PairClass::ParticleWall: return m;
    case PairClass::ParticleParticle: return 0.5 * m;  // m m / (m + m)
    case PairClass::ParticleBall: return m * M / (m + M);
  }
  return 0;
}

namespace {

// The shortest text that reads back as the same double ("0.3", "-5e-06", "7e-07"), so that messages and
// manifests carry no float noise ("0.29999999999999999") and lose nothing.
std::string format_double(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string node_text(const toml::node& n) {
  std::ostringstream o;
  if (auto s = n.as_string()) return "\"" + s->get() + "\"";
  if (auto d = n.as_floating_point()) return format_double(d->get());
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  n.visit([&](auto&& v) { o << v; });
  return o.str();
}

std::string where(const toml::node& n, const std::string& fallback) {
  const auto& src = n.source();
  std::string path = src.path ? *src.path : fallback;
  if (src.begin.line == 0) return path;
  return path + ":" + std::to_string(src.begin.line);
}

// One file of a scene's inheritance chain.
struct Layer {
  SceneText text;
  toml::table table;
};

// Reads typed keys from a chain of layers (child first), records which keys were read, and
// reports every problem with file:line, key, value and the accepted range.
class Reader {
 public:
  explicit Reader(std::vector<Layer>& layers) : layers_(layers) {}

  const toml::node* find(const std::string& table, const std::string& key, std::string* file) {
    read_.insert(table + "." + key);
    for (auto& l : layers_) {
      const toml::node* t = table.empty() ? &l.table : l.table.at_path(table).node();
      if (t && t->is_table()) {
        if (auto* n = t->as_table()->get(key)) {
          *file = l.text.path;
          return n;
        }
      }
    }
    return nullptr;
  }

  [[noreturn]] void fail(const toml::node* n, const std::string& file, const std::string& msg) {
    throw SceneError((n ? where(*n, file) : layers_.front().text.path) + ": " + msg);
  }

  static std::string name(const std::string& table, const std::string& key) {
    return table.empty() ? key : "[" + table + "] " + key;
  }

  const toml::node& require(const std::string& table, const std::string& key, const char* what,
                            std::string* file) {
    const toml::node* n = find(table, key, file);
    if (!n) {
      std::string chain;
      for (auto& l : layers_) chain += (chain.empty() ? "" : ", ") + l.text.path;
      throw SceneError(layers_.front().text.path + ": missing key " + name(table, key) + " (" + what +
                       "); looked in " + chain);
    }
    return *n;
  }

  // The getters the scene is read with: an error is recorded (errors()) and a value inside the accepted
  // range is returned, so that every error of a file is reported at once.
  double real(const std::string& table, const std::string& key, double lo, double hi, const char* unit,
              bool lo_open = false) {
    return collect([&] { return real_or_throw(table, key, lo, hi, unit, lo_open); }, lo_open ? hi : lo);
  }
  std::int64_t integer(const std::string& table, const std::string& key, std::int64_t lo, std::int64_t hi,
                       const char* unit) {
    return collect([&] { return integer_or_throw(table, key, lo, hi, unit); }, lo);
  }
  // An even integer (frame sizes: H.264 video with 4:2:0 chroma needs even widths and heights, and stills
  // are drawn at the same size as the video's frames).
  std::int64_t even_integer(const std::string& table, const std::string& key, std::int64_t lo, std::int64_t hi,
                            const char* unit, const char* why) {
    return collect([&] {
      const std::int64_t v = integer_or_throw(table, key, lo, hi, unit);
      std::string file;
      const auto& n = require(table, key, unit, &file);
      if (v % 2) fail(&n, file, "key " + name(table, key) + " = " + std::to_string(v) + " must be even (" + why + "); accepted: even values " +
                                    std::to_string(lo) + " <= value <= " + std::to_string(hi) + " [" + unit + "]");
      return v;
    }, lo);
  }
  bool boolean(const std::string& table, const std::string& key) {
    return collect([&] { return boolean_or_throw(table, key); }, false);
  }
  std::string string(const std::string& table, const std::string& key, const std::vector<std::string>& allowed,
                     bool required = true, const std::string& fallback = "") {
    return collect([&] { return string_or_throw(table, key, allowed, required, fallback); },
                   allowed.empty() ? fallback : allowed.front());
  }
  std::vector<double> reals(const std::string& table, const std::string& key, std::size_t count_lo,
                            std::size_t count_hi, double lo, double hi, const char* unit) {
    return collect([&] { return reals_or_throw(table, key, count_lo, count_hi, lo, hi, unit); },
                   std::vector<double>(std::max<std::size_t>(count_lo, 1), lo));
  }
  const std::vector<std::string>& errors() const { return errors_; }
  template <class F, class T>
  T collect(F&& f, T fallback) {
    try {
      return f();
    } catch (const SceneError& e) {
      errors_.push_back(e.what());
      return fallback;
    }
  }

  double real_or_throw(const std::string& table, const std::string& key, double lo, double hi,
                       const char* unit, bool lo_open) {
    std::string file;
    const auto& n = require(table, key, unit, &file);
    double v;
    if (auto d = n.as_floating_point()) v = d->get();
    else if (auto i = n.as_integer()) v = static_cast<double>(i->get());
    else fail(&n, file, "key " + name(table, key) + " = " + node_text(n) + " must be a number [" + unit + "]");
    check_range(n, file, table, key, v, lo, hi, unit, lo_open);
    return v;
  }

  void check_range(const toml::node& n, const std::string& file, const std::string& table,
                   const std::string& key, double v, double lo, double hi, const char* unit,
                   bool lo_open) {
    if (!std::isfinite(v))
      fail(&n, file, "key " + name(table, key) + " = " + format_double(v) + " is not finite; accepted range: " +
                         range_text(lo, hi, unit, lo_open));
    if (v < lo || v > hi || (lo_open && v == lo))
      fail(&n, file, "key " + name(table, key) + " = " + format_double(v) + " is out of range; accepted range: " +
                         range_text(lo, hi, unit, lo_open));
  }

  static std::string range_text(double lo, double hi, const char* unit, bool lo_open) {
    return format_double(lo) + (lo_open ? " < value <= " : " <= value <= ") + format_double(hi) + " [" + unit + "]";
  }

  std::int64_t integer_or_throw(const std::string& table, const std::string& key, std::int64_t lo, std::int64_t hi,
                                const char* unit) {
    std::string file;
    const auto& n = require(table, key, unit, &file);
    auto i = n.as_integer();
    if (!i) fail(&n, file, "key " + name(table, key) + " = " + node_text(n) + " must be an integer [" + unit + "]");
    if (i->get() < lo || i->get() > hi)
      fail(&n, file, "key " + name(table, key) + " = " + std::to_string(i->get()) +
                         " is out of range; accepted range: " + std::to_string(lo) + " <= value <= " +
                         std::to_string(hi) + " [" + unit + "]");
    return i->get();
  }

  bool boolean_or_throw(const std::string& table, const std::string& key) {
    std::string file;
    const auto& n = require(table, key, "true or false", &file);
    auto b = n.as_boolean();
    if (!b) fail(&n, file, "key " + name(table, key) + " = " + node_text(n) + " must be true or false");
    return b->get();
  }

  std::string string_or_throw(const std::string& table, const std::string& key, const std::vector<std::string>& allowed,
                              bool required, const std::string& fallback) {
    std::string file;
    const toml::node* n = required ? &require(table, key, "text", &file) : find(table, key, &file);
    if (!n) return fallback;
    auto s = n->as_string();
    std::string list;
    for (auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
    if (!s) fail(n, file, "key " + name(table, key) + " = " + node_text(*n) + " must be text" +
                             (allowed.empty() ? std::string() : "; accepted: " + list));
    if (!allowed.empty()) {
      bool ok = false;
      for (auto& a : allowed) ok |= (a == s->get());
      if (!ok) fail(n, file, "key " + name(table, key) + " = \"" + s->get() + "\" is not accepted; accepted: " + list);
    }
    return s->get();
  }

  std::vector<double> reals_or_throw(const std::string& table, const std::string& key, std::size_t count_lo,
                                     std::size_t count_hi, double lo, double hi, const char* unit) {
    std::string file;
    const auto& n = require(table, key, unit, &file);
    auto a = n.as_array();
    if (!a) fail(&n, file, "key " + name(table, key) + " = " + node_text(n) + " must be an array of numbers [" + unit + "]");
    if (a->size() < count_lo || a->size() > count_hi)
      fail(&n, file, "key " + name(table, key) + " has " + std::to_string(a->size()) + " elements; accepted: " +
                         std::to_string(count_lo) + " to " + std::to_string(count_hi));
    std::vector<double> out;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const auto& e = *a->get(i);
      double v;
      if (auto d = e.as_floating_point()) v = d->get();
      else if (auto k = e.as_integer()) v = static_cast<double>(k->get());
      else fail(&e, file, "key " + name(table, key) + "[" + std::to_string(i) + "] = " + node_text(e) +
                              " must be a number [" + unit + "]");
      check_range(e, file, table, key + "[" + std::to_string(i) + "]", v, lo, hi, unit, false);
      out.push_back(v);
    }
    return out;
  }

  // Every key present in any layer must have been read.
  void reject_unknown() {
    for (auto& l : layers_) walk(l.table, "", l.text.path);
  }

 private:
  std::vector<std::string> errors_;
  void walk(const toml::table& t, const std::string& prefix, const std::string& file) {
    for (auto&& [k, v] : t) {
      std::string key(k.str());
      std::string full = prefix.empty() ? key : prefix + "." + key;
      if (v.is_table()) {
        bool any = false;
        for (auto& r : read_) any |= r.rfind(full + ".", 0) == 0;
        if (!any) fail(&v, file, "unknown table [" + full + "]; known tables: " + known_tables());
        walk(*v.as_table(), full, file);
      } else if (!read_.count((prefix.empty() ? "" : prefix) + "." + key) && !read_.count(full)) {
        std::string known;
        for (auto& r : read_) {
          auto dot = r.rfind('.');
          if (r.substr(0, dot) == prefix) known += (known.empty() ? "" : ", ") + r.substr(dot + 1);
        }
        fail(&v, file, "unknown key " + name(prefix, key) + "; known keys here: " + known);
      }
    }
  }
  std::string known_tables() const {
    std::set<std::string> t;
    for (auto& r : read_) {
      auto dot = r.rfind('.');
      if (dot != std::string::npos && dot > 0) t.insert("[" + r.substr(0, dot) + "]");
    }
    std::string s;
    for (auto& x : t) s += (s.empty() ? "" : ", ") + x;
    return s;
  }

  std::vector<Layer>& layers_;
  std::set<std::string> read_;
};

#include "embedded_scenes.inc"

toml::table parse_toml(const SceneText& t) {
  try {
    return toml::parse(t.text, t.path);
  } catch (const toml::parse_error& e) {
    std::string path = e.source().path ? *e.source().path : t.path;
    throw SceneError(path + ":" + std::to_string(e.source().begin.line) + ": TOML syntax error: " +
                     std::string(e.description()));
  }
}

SceneText read_file_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw SceneError(p.string() + ": cannot open scene file");
  std::ostringstream s;
  s << in.rdbuf();
  return {p.string(), s.str()};
}

bool looks_like_path(const std::string& s) {
  return s.find('/') != std::string::npos || (s.size() > 5 && s.substr(s.size() - 5) == ".toml");
}

// Builds the inheritance chain of a scene: the file itself first, then its bases.
std::vector<Layer> load_chain(SceneText first, const std::filesystem::path& dir) {
  std::vector<Layer> layers;
  SceneText cur = std::move(first);
  std::filesystem::path cur_dir = dir;
  bool embedded = dir.empty();
  for (int depth = 0;; ++depth) {
    if (depth > 8) throw SceneError(cur.path + ": base chain deeper than 8 files (a cycle?)");
    Layer l{cur, parse_toml(cur)};
    std::optional<std::string> base;
    if (auto* b = l.table.get("base")) {
      auto s = b->as_string();
      if (!s) throw SceneError(where(*b, cur.path) + ": key base = " + node_text(*b) + " must be text (a scene name or a path)");
      base = s->get();
    }
    layers.push_back(std::move(l));
    if (!base) break;
    if (!embedded && looks_like_path(*base)) {
      auto p = cur_dir / *base;
      cur = read_file_text(p);
      cur_dir = p.parent_path();
    } else if (auto* e = find_embedded_scene(*base)) {
      cur = *e;
      embedded = true;
    } else {
      auto* bn = layers.back().table.get("base");
      throw SceneError(where(*bn, cur.path) + ": key base = \"" + *base +
                       "\" names no embedded scene (see `millviz list`) and no file");
    }
  }
  return layers;
}


void read_vial_and_kinematics(Reader& r, Scene& s) {
  // [vial]
  s.vial_radius_m = r.real("vial", "radius_m", 1e-3, 1.0, "m", true);
  s.vial_length_m = r.real("vial", "length_m", 1e-3, 1.0, "m", true);
  // [kinematics]
  s.frequency_hz = r.real("kinematics", "frequency_hz", 0.0, 100.0, "Hz", true);
  s.theta0_rad = r.real("kinematics", "theta0_deg", 0.0, 60.0, "deg") * kPi / 180.0;
  s.alpha0_rad = r.real("kinematics", "alpha0_deg", 0.0, 60.0, "deg") * kPi / 180.0;
  s.arm_length_m = r.real("kinematics", "arm_length_m", 0.0, 1.0, "m");
  s.phase_rad = r.real("kinematics", "phase_rad", -2 * kPi, 2 * kPi, "rad");
  s.k_alpha = r.real("kinematics", "k_alpha", 0.0, 4.0, "-");
  auto g = r.reals("kinematics", "gravity_m_s2", 3, 3, -1e3, 1e3, "m/s^2");
  s.gravity_m_s2 = {g[0], g[1], g[2]};
}

void read_charge_and_initial(Reader& r, Scene& s) {
  // [charge]
  s.particle_count = static_cast<int>(r.integer("charge", "particle_count", 0, 200000, "-"));
  s.particle_diameter_m = r.real("charge", "particle_diameter_m", 1e-6, 1e-2, "m");
  s.particle_mass_kg = r.real("charge", "particle_mass_kg", 1e-12, 1e-2, "kg");
  s.ball_diameter_m = r.real("charge", "ball_diameter_m", 1e-4, 0.05, "m");
  s.ball_mass_kg = r.real("charge", "ball_mass_kg", 1e-6, 1.0, "kg");
  // [initial]
  s.lattice_spacing_m = r.real("initial", "lattice_spacing_m", 1e-6, 0.05, "m");
  s.block_x_min_m = r.real("initial", "block_x_min_m", -0.5, 0.5, "m");
  s.block_radius_m = r.real("initial", "block_radius_m", 0.0, 0.5, "m");
  auto bp = r.reals("initial", "ball_position_m", 3, 3, -0.5, 0.5, "m");
  s.ball_position_m = {bp[0], bp[1], bp[2]};
  s.initial_jitter_m = r.real("initial", "jitter_m", 0.0, 1e-4, "m");
}

void read_contacts(Reader& r, Scene& s) {
  // [contacts]
  s.reading = r.string("contacts", "reading", {"design", "literal"});
  auto ce = r.string("contacts", "contact_end", {"zero_overlap", "no_attraction"});
  s.contact_end = ce == "zero_overlap" ? ContactEnd::ZeroOverlap : ContactEnd::NoAttraction;
  s.wall_set.kappa_kg_s2 = r.real("contacts.wall_set", "kappa_kg_s2", 0.0, 1e12, "kg/s^2", true);
  s.wall_set.gamma_kg_s = r.real("contacts.wall_set", "gamma_kg_s", 0.0, 1e6, "kg/s");
  s.particle_set.kappa_kg_s2 = r.real("contacts.particle_set", "kappa_kg_s2", 0.0, 1e12, "kg/s^2", true);
  s.particle_set.gamma_kg_s = r.real("contacts.particle_set", "gamma_kg_s", 0.0, 1e6, "kg/s");
  const char* class_keys[kPairClassCount] = {"ball_wall", "particle_wall", "particle_particle", "particle_ball"};
  for (const char* reading : {"design", "literal"}) {
    for (int c = 0; c < kPairClassCount; ++c) {
      auto set = r.string(std::string("contacts.") + reading, class_keys[c], {"wall", "particle"});
      if (s.reading == reading) {
        s.pair_set_name[c] = set;
        s.pair[c] = set == "wall" ? s.wall_set : s.particle_set;
      }
    }
  }
}

void read_integration_and_reaction(Reader& r, Scene& s) {
  // [integration]
  s.dt_s = r.real("integration", "dt_s", 0.0, 1e-3, "s", true);
  s.t_end_s = r.real("integration", "t_end_s", 0.0, 1e4, "s");
  s.wall_scheme = r.string("integration", "wall_scheme", {"exact", "explicit"}) == "exact" ? WallScheme::Exact
                                                                                         : WallScheme::Explicit;
  s.neighbour_skin_m = r.real("integration", "neighbour_skin_m", 0.0, 0.01, "m", true);
  s.seed = static_cast<std::uint64_t>(r.integer("integration", "seed", 0, std::int64_t(1) << 62, "-"));
  // [reaction]
  s.reaction_enabled = r.boolean("reaction", "enabled");
  s.rate_constant_per_s = r.real("reaction", "rate_constant_per_s", 1e-3, 1e5, "1/s");
  s.avrami_exponent = r.real("reaction", "avrami_exponent", 0.1, 10.0, "-");
  s.ignition_gap_m = r.real("reaction", "ignition_gap_m", 0.0, 0.01, "m");
  {
    std::string file;
    const auto& n = r.require("reaction", "alpha_min", "-", &file);
    double a = r.real("reaction", "alpha_min", 0.0, 1.0, "-");
    if (a >= 0.5)
      r.fail(&n, file, "key [reaction] alpha_min = " + format_double(a) +
                           " leaves an empty ignition window: the rule alpha_min <= alpha <= 1 - alpha_min needs "
                           "alpha_min < 0.5; accepted range: 0 <= value < 0.5 [-]");
    s.alpha_min = a;
  }
  s.relaxation_periods = r.real("reaction", "relaxation_periods", 0.0, 1000.0, "swing periods");
  s.check_interval_steps = static_cast<int>(r.integer("reaction", "check_interval_steps", 1, 1000000, "steps"));
  s.max_time_s = r.real("reaction", "max_time_s", 0.0, 1e4, "s", true);
}

void read_output_render_video(Reader& r, Scene& s) {
  // [output]
  s.snapshot_times_s = r.reals("output", "snapshot_times_s", 0, 100000, 0.0, 1e4, "s");
  s.histogram_times_s = r.reals("output", "histogram_times_s", 0, 100000, 0.0, 1e4, "s");
  s.histogram_bin_m = r.real("output", "histogram_bin_m", 1e-6, 1.0, "m", true);
  s.impact_log = r.boolean("output", "impact_log");
  s.impact_gap_m = r.real("output", "impact_gap_m", 0.0, 0.01, "m");
  s.energy_balance = r.boolean("output", "energy_balance");
  s.compactness_log = r.boolean("output", "compactness_log");
  s.alpha_cum_interval_s = r.real("output", "alpha_cum_interval_s", 0.0, 10.0, "s", true);
  // [render]
  s.camera = r.string("render", "camera", {"side", "oblique", "axial"});
  const char* even_why = "H.264 video frames with 4:2:0 chroma have even sizes, and stills share the video's size";
  s.width_px = static_cast<int>(r.even_integer("render", "width_px", 16, 8192, "px", even_why));
  s.height_px = static_cast<int>(r.even_integer("render", "height_px", 16, 8192, "px", even_why));
  s.msaa_samples = static_cast<int>(r.integer("render", "msaa_samples", 0, 16, "samples per pixel"));
  // [video]
  s.frame_interval_s = r.real("video", "frame_interval_s", 0.0, 10.0, "s", true);
  s.frame_rate_hz = static_cast<int>(r.integer("video", "frame_rate_hz", 1, 240, "frames/s"));
  s.encoder_threads = static_cast<int>(r.integer("video", "encoder_threads", 1, 64, "threads"));
  s.crf = static_cast<int>(r.integer("video", "crf", 0, 51, "-"));
  s.x264_preset = r.string("video", "preset", {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"});
}

void check_geometry(const Scene& s) {
  // Cross-key checks (geometry must hold the charge).
  auto fail_geom = [&](const std::string& msg) { throw SceneError(s.source + ": " + msg); };
  if (s.ball_diameter_m >= 2 * s.vial_radius_m || s.ball_diameter_m >= s.vial_length_m)
    fail_geom("[charge] ball_diameter_m = " + format_double(s.ball_diameter_m) +
              " does not fit the vial (needs < 2 [vial] radius_m and < [vial] length_m)");
  if (s.particle_diameter_m >= s.ball_diameter_m)
    fail_geom("[charge] particle_diameter_m = " + format_double(s.particle_diameter_m) +
              " must be smaller than [charge] ball_diameter_m = " + format_double(s.ball_diameter_m));
  for (double t : s.snapshot_times_s)
    if (t > s.max_time_s && t > s.t_end_s)
      fail_geom("[output] snapshot_times_s contains " + format_double(t) + " s, beyond both [integration] t_end_s and [reaction] max_time_s");
}

Scene build(std::vector<Layer>& layers, const std::string& name) {
  Reader r(layers);
  Scene s;
  s.name = name;
  s.source = layers.front().text.path;
  {
    std::string file;
    r.find("", "base", &file);
    s.description = r.string("", "description", {}, false, "");
  }
  // each group's checks across its keys may throw at once; the other groups are still read
  for (auto* read : {read_vial_and_kinematics, read_charge_and_initial, read_contacts, read_integration_and_reaction,
                     read_output_render_video})
    r.collect([&] { return (read(r, s), 0); }, 0);
  r.collect([&] { return (r.reject_unknown(), 0); }, 0);
  if (!r.errors().empty()) {  // every error of the file at once, each with file:line
    std::string all;
    for (const auto& e : r.errors()) all += (all.empty() ? "" : "\n") + e;
    throw SceneError(all);
  }
  check_geometry(s);
  return s;
}

}  // namespace

const std::vector<std::string>& embedded_scene_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& e : kEmbeddedScenes) v.emplace_back(e.name);
    return v;
  }();
  return names;
}

const SceneText* find_embedded_scene(const std::string& name) {
  static const std::map<std::string, SceneText> table = [] {
    std::map<std::string, SceneText> m;
    for (const auto& e : kEmbeddedScenes) m[e.name] = SceneText{std::string("scenes/") + e.name + ".toml", e.text};
    return m;
  }();
  auto it = table.find(name);
  return it == table.end() ? nullptr : &it->second;
}

Scene parse_scene(const SceneText& text) {
  auto layers = load_chain(text, std::filesystem::path(text.path).parent_path());
  auto stem = std::filesystem::path(text.path).stem().string();
  return build(layers, stem);
}

Scene load_scene_over(const std::string& base_name, const SceneText& keys, const std::string& name) {
  const SceneText* e = find_embedded_scene(base_name);
  if (!e) throw SceneError("scene \"" + base_name + "\" is not an embedded scene");
  std::vector<Layer> layers;
  layers.push_back(Layer{keys, parse_toml(keys)});
  if (auto* b = layers.front().table.get("base"))
    throw SceneError(where(*b, keys.path) + ": key base is not accepted here: the keys are laid over " + base_name);
  for (auto& l : load_chain(*e, {})) layers.push_back(std::move(l));
  return build(layers, name);
}

Scene load_scene(const std::string& name_or_path) {
  if (looks_like_path(name_or_path)) {
    std::filesystem::path p(name_or_path);
    if (!std::filesystem::exists(p)) throw SceneError(name_or_path + ": no such scene file");
    auto text = read_file_text(p);
    auto dir = p.parent_path();
    if (dir.empty()) dir = ".";
    auto layers = load_chain(text, dir);
    return build(layers, p.stem().string());
  }
  const SceneText* e = find_embedded_scene(name_or_path);
  if (!e) {
    std::string list;
    for (auto& n : embedded_scene_names()) list += (list.empty() ? "" : ", ") + n;
    throw SceneError("scene \"" + name_or_path + "\" is neither an embedded scene (" + list +
                     ") nor a path (give a path with '/' or ending in .toml)");
  }
  auto layers = load_chain(*e, {});
  return build(layers, name_or_path);
}

namespace {
// The text the input hashes are taken over: 17 significant digits, as the hashes have always been, so
// that a change of how values are shown to people (format_double) does not invalidate cached
// trajectories or ensemble plans.
std::string hash_double(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}
std::vector<ResolvedParameter> parameters_as(const Scene& s, std::string (*d)(double));
}  // namespace

std::vector<ResolvedParameter> resolved_parameters(const Scene& s) { return parameters_as(s, format_double); }

namespace {
std::vector<ResolvedParameter> parameters_as(const Scene& s, std::string (*d)(double)) {
  std::vector<ResolvedParameter> p = {
      {"vial.radius_m", d(s.vial_radius_m), "m"},
      {"vial.length_m", d(s.vial_length_m), "m"},
      {"kinematics.frequency_hz", d(s.frequency_hz), "Hz"},
      {"kinematics.theta0_rad", d(s.theta0_rad), "rad"},
      {"kinematics.alpha0_rad", d(s.alpha0_rad), "rad"},
      {"kinematics.arm_length_m", d(s.arm_length_m), "m"},
      {"kinematics.phase_rad", d(s.phase_rad), "rad"},
      {"kinematics.k_alpha", d(s.k_alpha), "-"},
      {"kinematics.gravity_m_s2", d(s.gravity_m_s2[0]) + "," + d(s.gravity_m_s2[1]) + "," + d(s.gravity_m_s2[2]), "m/s^2"},
      {"charge.particle_count", std::to_string(s.particle_count), "-"},
      {"charge.particle_diameter_m", d(s.particle_diameter_m), "m"},
      {"charge.particle_mass_kg", d(s.particle_mass_kg), "kg"},
      {"charge.ball_diameter_m", d(s.ball_diameter_m), "m"},
      {"charge.ball_mass_kg", d(s.ball_mass_kg), "kg"},
      {"initial.lattice_spacing_m", d(s.lattice_spacing_m), "m"},
      {"initial.block_x_min_m", d(s.block_x_min_m), "m"},
      {"initial.block_radius_m", d(s.block_radius_m), "m"},
      {"initial.ball_position_m", d(s.ball_position_m[0]) + "," + d(s.ball_position_m[1]) + "," + d(s.ball_position_m[2]), "m"},
      {"initial.jitter_m", d(s.initial_jitter_m), "m"},
      {"contacts.reading", s.reading, "-"},
      {"contacts.contact_end", s.contact_end == ContactEnd::ZeroOverlap ? "zero_overlap" : "no_attraction", "-"},
  };
  for (int c = 0; c < kPairClassCount; ++c) {
    std::string n = pair_class_name(static_cast<PairClass>(c));
    p.push_back({"contacts." + n + ".set", s.pair_set_name[c], "-"});
    p.push_back({"contacts." + n + ".kappa_kg_s2", d(s.pair[c].kappa_kg_s2), "kg/s^2"});
    p.push_back({"contacts." + n + ".gamma_kg_s", d(s.pair[c].gamma_kg_s), "kg/s"});
  }
  std::vector<ResolvedParameter> rest = {
      {"integration.dt_s", d(s.dt_s), "s"},
      {"integration.wall_scheme", wall_scheme_name(s.wall_scheme), "-"},
      {"integration.neighbour_skin_m", d(s.neighbour_skin_m), "m"},
      {"integration.seed", std::to_string(s.seed), "-"},
      {"integration.t_end_s", d(s.t_end_s), "s"},
      {"reaction.enabled", s.reaction_enabled ? "true" : "false", "-"},
      {"reaction.rate_constant_per_s", d(s.rate_constant_per_s), "1/s"},
      {"reaction.avrami_exponent", d(s.avrami_exponent), "-"},
      {"reaction.ignition_gap_m", d(s.ignition_gap_m), "m"},
      {"reaction.alpha_min", d(s.alpha_min), "-"},
      {"reaction.relaxation_periods", d(s.relaxation_periods), "swing periods"},
      {"reaction.check_interval_steps", std::to_string(s.check_interval_steps), "steps"},
      {"reaction.max_time_s", d(s.max_time_s), "s"},
      {"output.histogram_bin_m", d(s.histogram_bin_m), "m"},
      {"output.impact_gap_m", d(s.impact_gap_m), "m"},
      {"output.impact_log", s.impact_log ? "true" : "false", "-"},
      {"output.energy_balance", s.energy_balance ? "true" : "false", "-"},
      {"output.compactness_log", s.compactness_log ? "true" : "false", "-"},
      {"output.alpha_cum_interval_s", d(s.alpha_cum_interval_s), "s"},
      {"render.camera", s.camera, "-"},
      {"render.width_px", std::to_string(s.width_px), "px"},
      {"render.height_px", std::to_string(s.height_px), "px"},
      {"render.msaa_samples", std::to_string(s.msaa_samples), "samples per pixel"},
      {"video.frame_interval_s", d(s.frame_interval_s), "s"},
      {"video.frame_rate_hz", std::to_string(s.frame_rate_hz), "frames/s"},
      {"video.encoder_threads", std::to_string(s.encoder_threads), "threads"},
      {"video.crf", std::to_string(s.crf), "-"},
      {"video.preset", s.x264_preset, "-"},
  };
  p.insert(p.end(), rest.begin(), rest.end());
  auto list = [&](const std::vector<double>& v) {
    std::string t;
    for (double x : v) t += (t.empty() ? "" : ",") + d(x);
    return t;
  };
  p.push_back({"output.snapshot_times_s", list(s.snapshot_times_s), "s"});
  p.push_back({"output.histogram_times_s", list(s.histogram_times_s), "s"});
  return p;
}
}  // namespace

std::string mechanical_input_hash(const Scene& s) {
  std::string text;
  for (auto& p : parameters_as(s, hash_double)) {
    bool mech = p.key.rfind("vial.", 0) == 0 || p.key.rfind("kinematics.", 0) == 0 ||
                p.key.rfind("charge.", 0) == 0 || p.key.rfind("initial.", 0) == 0 ||
                p.key.rfind("contacts.", 0) == 0 || p.key == "integration.dt_s" ||
                p.key == "integration.wall_scheme" || p.key == "integration.seed" ||
                p.key == "integration.neighbour_skin_m";
    if (mech) text += p.key + "=" + p.value + "\n";
  }
  return sha256_hex(text);
}

std::string full_input_hash(const Scene& s) {
  std::string text;
  for (auto& p : parameters_as(s, hash_double)) text += p.key + "=" + p.value + "\n";
  return sha256_hex(text);
}

}  // namespace millviz
