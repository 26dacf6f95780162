#include "scene.h"
#include "constants.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <functional>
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

double Mechanics::effective_mass_kg(PairClass c) const {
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


// ---- The schema: one row per key (docs/scenes.md is generated from it by `millviz list --keys
// --markdown`). Each row reads its key (through the Reader: type, range, file:line in every message),
// stores it in the Scene, and gives its resolved parameters (the manifest's "parameters", and the text the
// input hashes are taken over, in the rows' order). Rows whose effect is kMechanics make up the mechanical
// input hash: equal for scenes that share a trajectory.

enum class Effect { kMechanics, kRun, kReaction, kOutputs, kImages, kVideo };
const char* effect_name(Effect e) {
  switch (e) {
    case Effect::kMechanics: return "mechanics";
    case Effect::kRun: return "run length";
    case Effect::kReaction: return "reaction";
    case Effect::kOutputs: return "outputs";
    case Effect::kImages: return "images";
    case Effect::kVideo: return "video";
  }
  return "?";
}

using Fmt = std::string (*)(double);
struct KeyRow {
  std::string section, name;  // TOML table and key; a derived row (no key): the class it resolves
  std::string type, unit, range;  // for docs/scenes.md (range: as the messages give it, or the accepted values)
  Effect effect;
  std::string doc;
  std::function<void(Reader&, Scene&)> read;  // empty: derived (nothing to read)
  std::function<void(const Scene&, Fmt, std::vector<ResolvedParameter>&)> resolve;  // empty: none of its own
};

std::string range_of(double lo, double hi, const char* unit, bool lo_open) {
  return format_double(lo) + (lo_open ? " < value <= " : " <= value <= ") + format_double(hi) + " [" + unit + "]";
}
std::string list_of(const std::vector<std::string>& v) {
  std::string t;
  for (const auto& x : v) t += (t.empty() ? "" : ", ") + ("\"" + x + "\"");
  return t;
}
std::string key_of(const std::string& sec, const std::string& name) { return sec + "." + name; }

// A number stored as `f` times `scale` (theta0_deg in rad); manifest: `mkey` (default section.name) in `munit`.
KeyRow real(const char* sec, const char* name, const char* unit, double lo, double hi, bool lo_open, double Scene::*f,
            Effect e, const char* doc, double scale = 1, const char* mname = nullptr, const char* munit = nullptr) {
  const std::string mkey = key_of(sec, mname ? mname : name), mu = munit ? munit : unit;
  return {sec, name, "number", unit, range_of(lo, hi, unit, lo_open), e, doc,
          [=](Reader& r, Scene& s) { s.*f = r.real(sec, name, lo, hi, unit, lo_open) * scale; },
          [=](const Scene& s, Fmt d, std::vector<ResolvedParameter>& out) { out.push_back({mkey, d(s.*f), mu}); }};
}
template <class I, class Section>
KeyRow integer(const char* sec, const char* name, const char* unit, std::int64_t lo, std::int64_t hi, I Section::*f, Effect e,
               const char* doc, const char* why_even = nullptr) {
  const std::string range = (why_even ? "even, " : "") + std::to_string(lo) + " <= value <= " + std::to_string(hi) + " [" + unit + "]";
  return {sec, name, why_even ? "even integer" : "integer", unit, range, e, doc,
          [=](Reader& r, Scene& s) {
            s.*f = static_cast<I>(why_even ? r.even_integer(sec, name, lo, hi, unit, why_even) : r.integer(sec, name, lo, hi, unit));
          },
          [=](const Scene& s, Fmt, std::vector<ResolvedParameter>& out) { out.push_back({key_of(sec, name), std::to_string(s.*f), unit}); }};
}
KeyRow boolean(const char* sec, const char* name, bool Scene::*f, Effect e, const char* doc) {
  return {sec, name, "true or false", "-", "true, false", e, doc, [=](Reader& r, Scene& s) { s.*f = r.boolean(sec, name); },
          [=](const Scene& s, Fmt, std::vector<ResolvedParameter>& out) { out.push_back({key_of(sec, name), s.*f ? "true" : "false", "-"}); }};
}
// Text among `allowed`, stored as text.
KeyRow text(const char* sec, const char* name, std::vector<std::string> allowed, std::string Scene::*f, Effect e, const char* doc,
            const char* mname = nullptr) {
  const std::string mkey = key_of(sec, mname ? mname : name);
  return {sec, name, "text", "-", list_of(allowed), e, doc, [=](Reader& r, Scene& s) { s.*f = r.string(sec, name, allowed); },
          [=](const Scene& s, Fmt, std::vector<ResolvedParameter>& out) { out.push_back({mkey, s.*f, "-"}); }};
}
// Three numbers (a vector in the vial or inertial frame).
KeyRow triple(const char* sec, const char* name, const char* unit, double lo, double hi, std::array<double, 3> Scene::*f, Effect e,
              const char* doc) {
  return {sec, name, "3 numbers", unit, range_of(lo, hi, unit, false) + " each", e, doc,
          [=](Reader& r, Scene& s) {
            const auto v = r.reals(sec, name, 3, 3, lo, hi, unit);
            s.*f = {v[0], v[1], v[2]};
          },
          [=](const Scene& s, Fmt d, std::vector<ResolvedParameter>& out) {
            out.push_back({key_of(sec, name), d((s.*f)[0]) + "," + d((s.*f)[1]) + "," + d((s.*f)[2]), unit});
          }};
}
// A list of times [s].
KeyRow times(const char* sec, const char* name, std::vector<double> Scene::*f, Effect e, const char* doc) {
  return {sec, name, "list of numbers", "s", "0 to 100000 values, each " + range_of(0.0, 1e4, "s", false), e, doc,
          [=](Reader& r, Scene& s) { s.*f = r.reals(sec, name, 0, 100000, 0.0, 1e4, "s"); },
          [=](const Scene& s, Fmt d, std::vector<ResolvedParameter>& out) {
            std::string t;
            for (double x : s.*f) t += (t.empty() ? "" : ",") + d(x);
            out.push_back({key_of(sec, name), t, "s"});
          }};
}

const char* const kClassKeys[kPairClassCount] = {"ball_wall", "particle_wall", "particle_particle", "particle_ball"};

// [contacts.target.<class>]: a class's set derived from a target restitution e and contact time t_c for an
// effective mass m (a study's "e = 0.5 at t_c = 100 us for the ball against a wall"), in place of the set the
// reading gives it. Inverting e = exp(-zeta pi / sqrt(1 - zeta^2)) and t_c = pi / omega_d (contact ending at
// zero overlap; sim/contact.cpp analyse_contact): ln e = -gamma t_c / (2 m), omega_d = pi / t_c, so
// gamma = -2 m ln(e) / t_c [kg/s] and kappa = m (pi^2 + ln(e)^2) / t_c^2 [kg/s^2]; or, at a stated kappa
// ("powder-wall restitution at the particle stiffness"), gamma = 2 zeta sqrt(kappa m) with
// zeta = -ln(e) / sqrt(pi^2 + ln(e)^2).
std::vector<KeyRow> target_rows(int c) {
  const Effect M = Effect::kMechanics;
  const std::string sec = std::string("contacts.target.") + kClassKeys[c];
  const std::string cls = pair_class_name(static_cast<PairClass>(c));
  auto given = [sec](Reader& r, const char* key) {
    std::string file;
    return r.find(sec, key, &file) != nullptr;
  };
  std::vector<KeyRow> rows;
  rows.push_back({sec, "restitution", "optional number", "-", "0 < value < 1 [-]", M,
                  "target restitution e of the " + cls + " class, with contact_time_s or kappa_kg_s2 (replaces the reading's set for the class)",
                  [=](Reader& r, Scene& s) {
                    const bool has_e = given(r, "restitution"), has_t = given(r, "contact_time_s"), has_k = given(r, "kappa_kg_s2");
                    const bool has_m = given(r, "mass_kg");
                    if (!has_e && !has_t && !has_k && !has_m) return;
                    std::string file;
                    const char* first = has_e ? "restitution" : has_t ? "contact_time_s" : has_k ? "kappa_kg_s2" : "mass_kg";
                    const toml::node* n = r.find(sec, first, &file);
                    if (!has_e || has_t == has_k)
                      r.collect([&]() -> int {
                        r.fail(n, file, "table [" + sec + "] needs restitution (0 < value < 1 [-]) and one of contact_time_s "
                                        "(0 < value <= 1 [s]) or kappa_kg_s2 (0 < value <= 1e+12 [kg/s^2]); mass_kg is optional "
                                        "(default: the class's effective mass)");
                      }, 0);
                    const double e = has_e ? r.real(sec, "restitution", 0.0, 1.0, "-", true) : 0.5;
                    if (has_e && e >= 1.0)
                      r.collect([&]() -> int {
                        r.fail(r.find(sec, "restitution", &file), file, "key [" + sec + "] restitution = 1 is an elastic contact, "
                               "which no dashpot gives; accepted range: 0 < value < 1 [-]");
                      }, 0);
                    const double tc = has_t ? r.real(sec, "contact_time_s", 0.0, 1.0, "s", true) : 0.0;
                    const double k = has_k ? r.real(sec, "kappa_kg_s2", 0.0, 1e12, "kg/s^2", true) : 0.0;
                    const double m = has_m ? r.real(sec, "mass_kg", 0.0, 1.0, "kg", true) : s.effective_mass_kg(static_cast<PairClass>(c));
                    if (!(e > 0.0 && e < 1.0 && (tc > 0.0) != (k > 0.0) && m > 0.0)) return;  // already reported
                    const double le = std::log(e);
                    if (tc > 0.0) {
                      s.pair[c] = {m * (kPi * kPi + le * le) / (tc * tc), -2.0 * m * le / tc};  // [kg/s^2], [kg/s]
                    } else {  // at a given stiffness: zeta = -ln e / sqrt(pi^2 + ln^2 e), gamma = 2 zeta sqrt(kappa m)
                      const double zeta = -le / std::sqrt(kPi * kPi + le * le);
                      s.pair[c] = {k, 2.0 * zeta * std::sqrt(k * m)};
                    }
                    s.pair_set_name[c] = "target";
                  },
                  {}});
  rows.push_back({sec, "kappa_kg_s2", "optional number", "kg/s^2", range_of(0.0, 1e12, "kg/s^2", true), M,
                  "stiffness kappa the target restitution is set at (instead of contact_time_s: gamma alone then gives e)", {}, {}});
  rows.push_back({sec, "contact_time_s", "optional number", "s", range_of(0.0, 1.0, "s", true), M,
                  "target contact time t_c of the " + cls + " class (with restitution)", {}, {}});
  rows.push_back({sec, "mass_kg", "optional number", "kg", range_of(0.0, 1.0, "kg", true), M,
                  "effective mass the target is designed for (default: the class's, " +
                      std::string(c == 0 ? "the ball's mass" : c == 1 ? "the particle's mass" : c == 2 ? "half the particle's mass" : "the reduced mass of particle and ball") + ")",
                  {}, {}});
  return rows;
}

std::vector<KeyRow> contact_rows() {
  const Effect M = Effect::kMechanics;
  std::vector<KeyRow> rows = {
      text("contacts", "reading", {"design", "literal"}, &Scene::reading, M,
           "which assignment of the two parameter sets to the four contact classes is used (docs/model.md)"),
      {"contacts", "contact_end", "text", "-", list_of({"zero_overlap", "no_attraction"}), M,
       "when a contact ends: at zero overlap, or once the normal force would attract",
       [](Reader& r, Scene& s) {
         s.contact_end = r.string("contacts", "contact_end", {"zero_overlap", "no_attraction"}) == "zero_overlap" ? ContactEnd::ZeroOverlap
                                                                                                         : ContactEnd::NoAttraction;
       },
       [](const Scene& s, Fmt, std::vector<ResolvedParameter>& out) {
         out.push_back({"contacts.contact_end", s.contact_end == ContactEnd::ZeroOverlap ? "zero_overlap" : "no_attraction", "-"});
       }},
  };
  for (const char* set : {"wall_set", "particle_set"}) {
    ContactSet Scene::*f = std::string(set) == "wall_set" ? &Scene::wall_set : &Scene::particle_set;
    const std::string sec = std::string("contacts.") + set;
    const char* what = std::string(set) == "wall_set" ? "the paper's reactor-wall set" : "the paper's particles-and-ball set";
    rows.push_back({sec, "kappa_kg_s2", "number", "kg/s^2", range_of(0.0, 1e12, "kg/s^2", true), M,
                    std::string("spring constant kappa of ") + what + ", Eq. (1)",
                    [=](Reader& r, Scene& s) { (s.*f).kappa_kg_s2 = r.real(sec, "kappa_kg_s2", 0.0, 1e12, "kg/s^2", true); }, {}});
    rows.push_back({sec, "gamma_kg_s", "number", "kg/s", range_of(0.0, 1e6, "kg/s", false), M,
                    std::string("damping coefficient gamma of ") + what + ", Eq. (1)",
                    [=](Reader& r, Scene& s) { (s.*f).gamma_kg_s = r.real(sec, "gamma_kg_s", 0.0, 1e6, "kg/s"); }, {}});
  }
  for (const char* reading : {"design", "literal"})
    for (int c = 0; c < kPairClassCount; ++c) {
      const std::string sec = std::string("contacts.") + reading;
      rows.push_back({sec, kClassKeys[c], "text", "-", list_of({"wall", "particle"}), M,
                      std::string("the set of the ") + pair_class_name(static_cast<PairClass>(c)) + " class in the " + reading + " reading",
                      [=](Reader& r, Scene& s) {
                        const std::string set = r.string(sec, kClassKeys[c], {"wall", "particle"});
                        if (s.reading == reading) s.pair_set_name[c] = set, s.pair[c] = set == "wall" ? s.wall_set : s.particle_set;
                      },
                      {}});
    }
  for (int c = 0; c < kPairClassCount; ++c) {
    auto more = target_rows(c);
    rows.insert(rows.end(), more.begin(), more.end());
  }
  for (int c = 0; c < kPairClassCount; ++c) {
    const std::string n = pair_class_name(static_cast<PairClass>(c));
    rows.push_back({"contacts", n, "(derived)", "kg/s^2, kg/s", "", M,
                    "manifest only: the set the reading gives the class, its kappa [kg/s^2] and gamma [kg/s]", {},
                    [=](const Scene& s, Fmt d, std::vector<ResolvedParameter>& out) {
                      out.push_back({"contacts." + n + ".set", s.pair_set_name[c], "-"});
                      out.push_back({"contacts." + n + ".kappa_kg_s2", d(s.pair[c].kappa_kg_s2), "kg/s^2"});
                      out.push_back({"contacts." + n + ".gamma_kg_s", d(s.pair[c].gamma_kg_s), "kg/s"});
                    }});
  }
  return rows;
}

std::vector<KeyRow> mechanics_rows() {
  const Effect M = Effect::kMechanics;
  const double deg = kPi / 180.0;
  return {
      real("vial", "radius_m", "m", 1e-3, 1.0, true, &Scene::vial_radius_m, M, "inner radius of the cylindrical vial"),
      real("vial", "length_m", "m", 1e-3, 1.0, true, &Scene::vial_length_m, M, "inner length (bases at x = +-length/2)"),
      real("kinematics", "frequency_hz", "Hz", 0.0, 100.0, true, &Scene::frequency_hz, M, "swing frequency nu (Table 1: 11.6, 14.6, 21.6)"),
      real("kinematics", "theta0_deg", "deg", 0.0, 60.0, false, &Scene::theta0_rad, M, "vertical swing amplitude theta0 (manifest: in rad)",
           deg, "theta0_rad", "rad"),
      real("kinematics", "alpha0_deg", "deg", 0.0, 60.0, false, &Scene::alpha0_rad, M, "horizontal swing amplitude alpha0 (manifest: in rad)",
           deg, "alpha0_rad", "rad"),
      real("kinematics", "arm_length_m", "m", 0.0, 1.0, false, &Scene::arm_length_m, M, "fulcrum to vial centre L"),
      real("kinematics", "phase_rad", "rad", -2 * kPi, 2 * kPi, false, &Scene::phase_rad, M, "phase phi of alpha(t) = alpha0 cos(k_alpha omega t + phi)"),
      real("kinematics", "k_alpha", "-", 0.0, 4.0, false, &Scene::k_alpha, M,
           "frequency ratio k_alpha of alpha to theta (2 with phase_rad = pi/2: the base ends trace a figure-eight)"),
      real("kinematics", "lateral_amplitude_m", "m", 0.0, 0.05, false, &Scene::lateral_amplitude_m, M,
           "amplitude a of a sideways translation of the fulcrum, d(t) = a cos(omega t + phi_lat) along the inertial y axis (0: the paper's motion)"),
      real("kinematics", "lateral_phase_rad", "rad", -2 * kPi, 2 * kPi, false, &Scene::lateral_phase_rad, M, "phase phi_lat of that translation"),
      triple("kinematics", "gravity_m_s2", "m/s^2", -1e3, 1e3, &Scene::gravity_m_s2, M, "gravity in the inertial frame (the paper neglects it: 0)"),
      integer("charge", "particle_count", "-", 0, 200000, &Scene::particle_count, M, "powder particles"),
      real("charge", "particle_diameter_m", "m", 1e-6, 1e-2, false, &Scene::particle_diameter_m, M, "powder particle diameter"),
      real("charge", "particle_mass_kg", "kg", 1e-12, 1e-2, false, &Scene::particle_mass_kg, M, "powder particle mass"),
      real("charge", "ball_diameter_m", "m", 1e-4, 0.05, false, &Scene::ball_diameter_m, M, "milling ball diameter"),
      real("charge", "ball_mass_kg", "kg", 1e-6, 1.0, false, &Scene::ball_mass_kg, M, "milling ball mass"),
      real("initial", "lattice_spacing_m", "m", 1e-6, 0.05, false, &Scene::lattice_spacing_m, M, "centre-to-centre spacing of the initial particle array"),
      real("initial", "block_x_min_m", "m", -0.5, 0.5, false, &Scene::block_x_min_m, M, "x of the array's first layer"),
      real("initial", "block_radius_m", "m", 0.0, 0.5, false, &Scene::block_radius_m, M, "radius of the disc that holds each layer"),
      triple("initial", "ball_position_m", "m", -0.5, 0.5, &Scene::ball_position_m, M, "initial ball centre (vial frame)"),
      real("initial", "jitter_m", "m", 0.0, 1e-4, false, &Scene::initial_jitter_m, M,
           "each body's start displaced by a uniform offset up to this per axis, drawn with the seed (0: the bare lattice)"),
  };
}

// [reaction] alpha_min: the window alpha_min <= alpha <= 1 - alpha_min must not be empty.
KeyRow alpha_min_row() {
  return {"reaction", "alpha_min", "number", "-", "0 <= value < 0.5 [-]", Effect::kReaction,
          "lower threshold of the conversion window of propagation; alpha_max = 1 - alpha_min",
          [](Reader& r, Scene& s) {
            std::string file;
            const toml::node* n = r.find("reaction", "alpha_min", &file);
            const double a = r.real("reaction", "alpha_min", 0.0, 1.0, "-");
            if (n && a >= 0.5)
              r.collect([&]() -> int {
                r.fail(n, file, "key [reaction] alpha_min = " + format_double(a) +
                                    " leaves an empty ignition window: the rule alpha_min <= alpha <= 1 - alpha_min needs "
                                    "alpha_min < 0.5; accepted range: 0 <= value < 0.5 [-]");
              }, 0);
            s.alpha_min = a;
          },
          [](const Scene& s, Fmt d, std::vector<ResolvedParameter>& out) { out.push_back({"reaction.alpha_min", d(s.alpha_min), "-"}); }};
}

std::vector<KeyRow> run_rows() {
  const Effect M = Effect::kMechanics, R = Effect::kReaction;
  return {
      real("integration", "dt_s", "s", 0.0, 1e-3, true, &Scene::dt_s, M, "time step"),
      {"integration", "wall_scheme", "text", "-", list_of({"exact", "explicit"}), M,
       "wall contacts integrated exactly over each step, or explicitly (docs/model.md)",
       [](Reader& r, Scene& s) {
         s.wall_scheme = r.string("integration", "wall_scheme", {"exact", "explicit"}) == "exact" ? WallScheme::Exact : WallScheme::Explicit;
       },
       [](const Scene& s, Fmt, std::vector<ResolvedParameter>& out) {
         out.push_back({"integration.wall_scheme", wall_scheme_name(s.wall_scheme), "-"});
       }},
      real("integration", "neighbour_skin_m", "m", 0.0, 0.01, true, &Scene::neighbour_skin_m, M, "Verlet-list skin"),
      integer("integration", "seed", "-", 0, std::int64_t(1) << 62, &Scene::seed, M, "seed of every random choice (jitter, ignition draws)"),
      real("integration", "t_end_s", "s", 0.0, 1e4, false, &Scene::t_end_s, Effect::kRun, "simulated time of `run` without the reaction"),
      boolean("reaction", "enabled", &Scene::reaction_enabled, R, "run the reaction model with the mechanics"),
      real("reaction", "rate_constant_per_s", "1/s", 1e-3, 1e5, false, &Scene::rate_constant_per_s, R, "k of Eq. (2)"),
      real("reaction", "avrami_exponent", "-", 0.1, 10.0, false, &Scene::avrami_exponent, R, "n of Eq. (2)"),
      real("reaction", "ignition_gap_m", "m", 0.0, 0.01, false, &Scene::ignition_gap_m, R, "d_ig: surface gap within which a particle can ignite a neighbour"),
      alpha_min_row(),
      real("reaction", "relaxation_periods", "swing periods", 0.0, 1000.0, false, &Scene::relaxation_periods, R, "no ignition before this many swings"),
      integer("reaction", "check_interval_steps", "steps", 1, 1000000, &Scene::check_interval_steps, R, "steps between propagation checks"),
      real("reaction", "max_time_s", "s", 0.0, 1e4, true, &Scene::max_time_s, Effect::kRun,
           "horizon of a reaction run (it stops earlier once alpha_cum >= 1 - 1e-6)"),
  };
}

std::vector<KeyRow> output_rows() {
  const Effect O = Effect::kOutputs, I = Effect::kImages, V = Effect::kVideo;
  const char* even_why = "H.264 video frames with 4:2:0 chroma have even sizes, and stills share the video's size";
  return {
      real("output", "histogram_bin_m", "m", 1e-6, 1.0, true, &Scene::histogram_bin_m, O, "bin width of the x histograms (paper Figure 3)"),
      real("output", "impact_gap_m", "m", 0.0, 0.01, false, &Scene::impact_gap_m, O, "ball-wall surface gap that opens and closes an impact"),
      boolean("output", "impact_log", &Scene::impact_log, O, "write impacts.csv"),
      boolean("output", "energy_balance", &Scene::energy_balance, O, "track the energy balance (manifest indicator, energy.csv)"),
      boolean("output", "compactness_log", &Scene::compactness_log, O, "write compactness.csv"),
      real("output", "alpha_cum_interval_s", "s", 0.0, 10.0, true, &Scene::alpha_cum_interval_s, O, "time grid of alpha_cum.csv"),
      text("render", "camera", {"side", "oblique", "axial"}, &Scene::camera, I, "view of stills and video frames"),
      integer("render", "width_px", "px", 16, 8192, &Scene::width_px, I, "frame width", even_why),
      integer("render", "height_px", "px", 16, 8192, &Scene::height_px, I, "frame height", even_why),
      integer("render", "msaa_samples", "samples per pixel", 0, 16, &Scene::msaa_samples, I, "multisampling (0: off)"),
      real("video", "frame_interval_s", "s", 0.0, 10.0, true, &Scene::frame_interval_s, V, "simulated time between frames (68 frames per 14.6 Hz swing)"),
      integer("video", "frame_rate_hz", "frames/s", 1, 240, &Scene::frame_rate_hz, V, "frame rate of the MP4"),
      integer("video", "encoder_threads", "threads", 1, 64, &Scene::encoder_threads, V, "libx264 threads (fixed: the bytes depend on it)"),
      integer("video", "crf", "-", 0, 51, &Scene::crf, V, "x264 constant rate factor"),
      text("video", "preset", {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"},
           &Scene::x264_preset, V, "x264 speed preset (docs/outputs.md \"Encoder preset\")"),
      times("output", "snapshot_times_s", &Scene::snapshot_times_s, O, "times of the VTK snapshots"),
      integer("output", "snapshot_count", "snapshots", 0, 1000, &Scene::snapshot_count, O,
              "VTK snapshots evenly spaced from 0 to the simulated end (to 1/128 of the horizon), besides snapshot_times_s; 0: none"),
      times("output", "histogram_times_s", &Scene::histogram_times_s, O, "times of the x histograms (the default: Figure 3's, in swing 3 at 14.6 Hz)"),
  };
}

// The schema's rows in the manifest's order (which is also the order the hashes are taken in).
const std::vector<KeyRow>& schema_rows() {
  static const std::vector<KeyRow> rows = [] {
    std::vector<KeyRow> all = mechanics_rows();
    for (auto* part : {contact_rows, run_rows, output_rows}) {
      auto more = part();
      all.insert(all.end(), more.begin(), more.end());
    }
    return all;
  }();
  return rows;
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
  for (const KeyRow& k : schema_rows())  // each key's error is recorded, and the other keys are still read
    if (k.read) k.read(r, s);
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

std::string overlay_scene_text(const std::string& base_ref, const SceneText& keys, const std::vector<KeyValue>& set) {
  toml::table t = parse_toml(keys);
  if (const toml::node* b = t.get("base")) throw SceneError(where(*b, keys.path) + ": key base is not accepted here (the base is " + base_ref + ")");
  for (const KeyValue& kv : set) {
    toml::table* sec = &t;
    std::string path;
    for (std::size_t a = 0; a <= kv.section.size();) {  // the section's dotted path, tables created as needed
      const std::size_t b = std::min(kv.section.find('.', a), kv.section.size());
      const std::string part = kv.section.substr(a, b - a);
      path += (path.empty() ? "" : ".") + part;
      toml::node* n = sec->get(part);
      if (n && !n->is_table()) throw SceneError(where(*n, keys.path) + ": " + path + " must be a table");
      if (!n) n = &sec->insert(part, toml::table{}).first->second;
      sec = n->as_table();
      a = b + 1;
    }
    if (const toml::node* n = sec->get(kv.key))
      throw SceneError(where(*n, keys.path) + ": key [" + kv.section + "] " + kv.key + " is set by the command (" + kv.value + ") and cannot be given here");
    toml::table v = toml::parse("v = " + kv.value);
    sec->insert(kv.key, *v.get("v"));
  }
  std::ostringstream o;
  o << "base = \"" << base_ref << "\"\n" << toml::toml_formatter(t) << "\n";
  return o.str();
}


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
std::vector<ResolvedParameter> parameters_as(const Scene& s, Fmt d, bool mechanics_only = false);
}  // namespace

std::vector<ResolvedParameter> resolved_parameters(const Scene& s) { return parameters_as(s, format_double); }

namespace {
std::vector<ResolvedParameter> parameters_as(const Scene& s, Fmt d, bool mechanics_only) {
  std::vector<ResolvedParameter> p;
  for (const KeyRow& k : schema_rows())
    if (k.resolve && (!mechanics_only || k.effect == Effect::kMechanics)) k.resolve(s, d, p);
  return p;
}
}  // namespace

std::string mechanical_input_hash(const Scene& s) {
  std::string text;
  for (auto& p : parameters_as(s, hash_double, true)) text += p.key + "=" + p.value + "\n";
  return sha256_hex(text);
}

std::string full_input_hash(const Scene& s) {
  std::string text;
  for (auto& p : parameters_as(s, hash_double)) text += p.key + "=" + p.value + "\n";
  return sha256_hex(text);
}

std::vector<SceneKeyDoc> scene_schema() {
  const SceneText* base = find_embedded_scene("base");
  const toml::table t = parse_toml(*base);
  std::vector<SceneKeyDoc> docs = {
      {"", "base", "text", "-", "an embedded scene (millviz list) or a file relative to this one", "", "all", "the scene this one inherits every key from"},
      {"", "description", "text", "-", "any", node_text(*t.get("description")), "none", "free text"},
  };
  for (const KeyRow& k : schema_rows()) {
    const toml::node* sec = t.at_path(k.section).node();
    const toml::node* n = k.read && sec && sec->is_table() ? sec->as_table()->get(k.name) : nullptr;
    const bool optional = k.type.rfind("optional ", 0) == 0;  // no value in base.toml: absent unless a scene gives it
    docs.push_back({k.section, k.name, k.type, k.unit, k.range, n ? node_text(*n) : optional ? "absent" : "", effect_name(k.effect), k.doc});
  }
  return docs;
}

std::string scene_schema_markdown() {
  std::string md =
      "# Scene keys\n\n"
      "Generated by `millviz list --keys --markdown` from the schema in `scenes/scene.cpp` (the table that parsing, its error "
      "messages, the manifest's parameters and the input hashes all use); test `scene_schema_doc` fails when this page is "
      "stale. A scene is a TOML file; `base = \"run01\"` inherits every key of an embedded scene (or a file), and a key "
      "given again replaces it. Every key must be known and every value inside its range: a message names the file, its "
      "line, the key, the value and the accepted range. Default: the value in `scenes/base.toml`, which every embedded "
      "scene inherits (runs 1-16 set the Table 1 values of [kinematics] frequency_hz and [reaction] over it). Effect: "
      "what the key changes; keys of effect *mechanics* make up the mechanical input hash, so scenes that differ only in "
      "the others share one trajectory (docs/outputs.md \"Trajectory cache, reaction replay and resumption\").\n";
  // the rows by section, the sections in the order they first appear (the manifest's order puts two
  // [output] keys last)
  const std::vector<SceneKeyDoc> rows = scene_schema();
  auto group_of = [](const SceneKeyDoc& k) { return k.section + (k.type == "(derived)" ? " derived" : ""); };
  std::vector<std::string> groups;
  for (const auto& k : rows)
    if (std::find(groups.begin(), groups.end(), group_of(k)) == groups.end()) groups.push_back(group_of(k));
  auto cell = [](std::string v) {
    for (std::size_t i = 0; (i = v.find('|', i)) != std::string::npos; i += 2) v.replace(i, 1, "\\|");
    return v;
  };
  for (const auto& g : groups) {
    const SceneKeyDoc& first = *std::find_if(rows.begin(), rows.end(), [&](const SceneKeyDoc& k) { return group_of(k) == g; });
    const std::string heading = first.section.empty()          ? std::string("Top level")
                                : first.type == "(derived)" ? "Resolved from [" + first.section + "] (in the manifest; not keys)"
                                                            : "[" + first.section + "]";
    md += "\n## " + heading + "\n\n| key | type | unit | accepted | default | effect | meaning |\n|---|---|---|---|---|---|---|\n";
    for (const auto& k : rows)
      if (group_of(k) == g)
        md += "| `" + k.name + "` | " + k.type + " | " + cell(k.unit) + " | " + cell(k.range) + " | " +
              (k.default_text.empty() ? std::string("–") : "`" + cell(k.default_text) + "`") + " | " + k.effect + " | " + cell(k.doc) + " |\n";
  }
  return md;
}

}  // namespace millviz
