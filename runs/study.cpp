// `millviz study` (runs/study.h, docs/studies.md).
#include "study.h"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "claims.h"
#include "git_revision.h"
#include "hash.h"
#include "io.h"
#include "plot.h"
#include "run_folder.h"
#include "trajectory_store.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

// ---- The study file ----

class StudyReader {
 public:
  StudyReader(const fs::path& file, const std::string& text) : file_(file.string()) {
    try {
      t_ = toml::parse(text, file_);
    } catch (const toml::parse_error& e) {
      throw SceneError(file_ + ":" + std::to_string(e.source().begin.line) + ": TOML syntax error: " + std::string(e.description()));
    }
  }
  [[noreturn]] void fail(const toml::node* n, const std::string& msg) const {
    const int line = n ? static_cast<int>(n->source().begin.line) : 0;
    throw SceneError(file_ + (line ? ":" + std::to_string(line) : std::string()) + ": " + msg);
  }
  const toml::table& table() const { return t_; }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  toml::table t_;
};

// A scalar as TOML value text; anything else is refused.
std::string value_text(const StudyReader& r, const toml::node& n, const std::string& what) {
  if (auto s = n.as_string()) {
    const std::string& v = s->get();
    if (v.find_first_of("\"\\\n") != std::string::npos) r.fail(&n, what + ": a text value may not hold quotes, backslashes or line breaks");
    return "\"" + v + "\"";
  }
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto d = n.as_floating_point()) {
    if (!std::isfinite(d->get())) r.fail(&n, what + " = " + fmt(d->get()) + " is not finite");
    return fmt(d->get());
  }
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  r.fail(&n, what + " must be a number, a text or true/false");
}

// "contacts.target.ball_wall.restitution" -> section "contacts.target.ball_wall", key "restitution".
std::pair<std::string, std::string> split_key(const StudyReader& r, const toml::node& n, const std::string& dotted, const char* table) {
  const auto dot = dotted.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == dotted.size())
    r.fail(&n, "[" + std::string(table) + "] \"" + dotted + "\": name a scene key as \"section.key\" (e.g. \"integration.dt_s\"; docs/scenes.md)");
  const std::string sec = dotted.substr(0, dot), key = dotted.substr(dot + 1);
  if ((sec == "integration" && key == "seed") || (sec == "contacts" && key == "reading") || (sec.empty() && key == "base"))
    r.fail(&n, "[" + std::string(table) + "] \"" + dotted + "\" is set by the study itself (seeds, readings); it cannot be varied or fixed");
  return {sec, key};
}

std::vector<std::string> text_list(const StudyReader& r, const char* key, std::vector<std::string> fallback) {
  const toml::node* n = r.table().get(key);
  if (!n) return fallback;
  const toml::array* a = n->as_array();
  if (!a || a->empty()) r.fail(n, std::string(key) + " must be a non-empty list of texts");
  std::vector<std::string> out;
  for (const auto& e : *a) {
    if (!e.is_string()) r.fail(&e, std::string(key) + ": every entry must be a text");
    out.push_back(e.as_string()->get());
  }
  return out;
}

void read_header(const StudyReader& r, Study& s) {
  static const std::set<std::string> known = {"description", "runs", "seeds", "readings", "grid", "vary", "fixed", "claims"};
  for (const auto& [k, v] : r.table())
    if (!known.count(std::string(k.str())))
      r.fail(&v, "unknown key " + std::string(k.str()) + "; accepted: description, runs, seeds, readings, grid, [vary], [fixed], [[claims]]");
  const toml::node* d = r.table().get("description");
  if (!d || !d->is_string() || d->as_string()->get().empty()) r.fail(d, "description: a text saying what the study asks (required)");
  s.description = d->as_string()->get();
  s.runs = text_list(r, "runs", {});
  if (s.runs.empty()) r.fail(nullptr, "runs: the scenes of every point (e.g. [\"run01\"] or [\"table1\"]) are required");
  if (const toml::node* n = r.table().get("seeds")) {
    if (!n->is_integer() || n->as_integer()->get() < 1 || n->as_integer()->get() > 10000)
      r.fail(n, "seeds must be an integer, 1 <= value <= 10000 (seeds 1..N of every point)");
    s.seeds = static_cast<int>(n->as_integer()->get());
  }
  s.readings = text_list(r, "readings", {"design"});
  for (const auto& rd : s.readings)
    if (rd != "design" && rd != "literal") r.fail(r.table().get("readings"), "readings: \"" + rd + "\" is not accepted; accepted: \"design\", \"literal\"");
  if (const toml::node* g = r.table().get("grid")) {
    if (!g->is_boolean()) r.fail(g, "grid must be true (every combination of the varied keys) or false (one key at a time)");
    s.grid = g->as_boolean()->get();
  }
}

void read_vary(const StudyReader& r, Study& s) {
  const toml::node* v = r.table().get("vary");
  if (!v || !v->is_table() || v->as_table()->empty()) r.fail(v, "[vary]: at least one scene key with its list of values is required");
  for (const auto& [k, n] : *v->as_table()) {
    StudyKey key;
    std::tie(key.section, key.key) = split_key(r, n, std::string(k.str()), "vary");
    key.line = static_cast<int>(n.source().begin.line);
    const toml::array* a = n.as_array();
    if (!a || a->empty() || a->size() > 100) r.fail(&n, "[vary] \"" + key.name() + "\" must be a list of 1 to 100 values");
    bool numeric = true;
    for (const auto& e : *a) {
      key.values.push_back(value_text(r, e, "[vary] \"" + key.name() + "\""));
      numeric = numeric && e.is_number();
      if (e.is_number()) key.numbers.push_back(e.value<double>().value_or(0.0));
    }
    if (!numeric) key.numbers.clear();
    s.vary.push_back(std::move(key));
  }
  std::sort(s.vary.begin(), s.vary.end(), [](const StudyKey& a, const StudyKey& b) { return a.line < b.line; });
  if (const toml::node* f = r.table().get("fixed")) {
    if (!f->is_table()) r.fail(f, "[fixed] must be a table of scene keys (\"section.key\" = value)");
    for (const auto& [k, n] : *f->as_table()) {
      const auto [sec, key] = split_key(r, n, std::string(k.str()), "fixed");
      for (const auto& vk : s.vary)
        if (vk.section == sec && vk.key == key) r.fail(&n, "[fixed] \"" + vk.name() + "\" is also varied");
      s.fixed.push_back({sec, key, value_text(r, n, "[fixed] \"" + std::string(k.str()) + "\"")});
    }
  }
}

StudyClaim read_claim(const StudyReader& r, const toml::table& c) {
  StudyClaim out;
  out.line = static_cast<int>(c.source().begin.line);
  for (const auto& [k, v] : c)
    if (k.str() != "id" && k.str() != "explains" && k.str() != "range" && k.str() != "why")
      r.fail(&v, "[[claims]]: unknown key " + std::string(k.str()) + "; accepted: id, explains, range, why");
  const toml::node* id = c.get("id");
  if (!id || !id->is_string() || !is_claim_id(id->as_string()->get())) {
    std::string ids;
    for (const auto& i : fixed_claim_ids()) ids += ", " + i;
    r.fail(id ? id : &c, "[[claims]] id must name a claim of docs/claims.md; accepted: impacts_per_swing_<nu>" + ids);
  }
  out.id = id->as_string()->get();
  const toml::node* e = c.get("explains");
  const std::string ex = e && e->is_string() ? e->as_string()->get() : "";
  if (ex != "agrees" && ex != "value_in")
    r.fail(e ? e : &c, "[[claims]] " + out.id + ": explains must be \"agrees\" (the primary verdict agrees at a point) or \"value_in\" "
                                                "(its median lies in range = [lo, hi] at a point), fixed before the study runs");
  out.explains = ex;
  const toml::node* rg = c.get("range");
  if (ex == "value_in") {
    const toml::array* a = rg ? rg->as_array() : nullptr;
    if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number() ||
        !((*a)[0].value<double>().value_or(0) < (*a)[1].value<double>().value_or(0)))
      r.fail(rg ? rg : &c, "[[claims]] " + out.id + ": explains = \"value_in\" needs range = [lo, hi] with lo < hi");
    out.lo = (*a)[0].value<double>().value_or(0), out.hi = (*a)[1].value<double>().value_or(0);
  } else if (rg) {
    r.fail(rg, "[[claims]] " + out.id + ": range goes with explains = \"value_in\" only");
  }
  if (const toml::node* w = c.get("why")) out.why = w->value<std::string>().value_or("");
  return out;
}

void read_claims(const StudyReader& r, Study& s) {
  const toml::node* c = r.table().get("claims");
  const toml::array* a = c ? c->as_array() : nullptr;
  if (!a || a->empty()) r.fail(c, "[[claims]]: at least one claim with its prior outcome is required");
  for (const auto& e : *a) {
    if (!e.is_table()) r.fail(&e, "[[claims]] entries must be tables (id, explains, range, why)");
    s.claims.push_back(read_claim(r, *e.as_table()));
  }
}

// Every point's keys over every run and reading, as the ensemble will load them: a bad value is refused
// here, naming the study file and the varied key's line.
void check_points(const Study& s, const std::vector<StudyPoint>& points) {
  for (const auto& run : expand_scene_args(s.runs)) {
    const std::string ref = base_reference(load_scene(run), run);
    for (const auto& p : points)
      for (const auto& rd : s.readings) try {
          parse_scene({fs::absolute(s.file).string(), overlay_scene_text(ref, {s.file.string(), p.keys_text},
                                                            {{"integration", "seed", "1"}, {"contacts", "reading", "\"" + rd + "\""}})});
        } catch (const SceneError& e) {
          int line = 0;
          for (std::size_t k = 0; k < s.vary.size(); ++k)
            if (p.choice[k] >= 0 && !line) line = s.vary[k].line;
          throw SceneError(s.file.string() + (line ? ":" + std::to_string(line) : std::string()) + ": point " + p.name + " (" + p.label +
                           ") over " + run + ", " + rd + " reading: " + e.what());
        }
  }
}

}  // namespace

Study read_study(const fs::path& file) {
  if (!fs::is_regular_file(file)) throw SceneError(file.string() + ": no such study file");
  Study s;
  s.file = file;
  s.text = read_file(file);
  const StudyReader r(file, s.text);
  read_header(r, s);
  for (auto& run : s.runs)  // a scene file is named relative to the study file, as a scene's base is
    if (run != "table1" && !find_embedded_scene(run) && fs::path(run).is_relative())
      run = (file.parent_path() / run).lexically_normal().string();
  read_vary(r, s);
  read_claims(r, s);
  check_points(s, study_points(s));
  return s;
}

namespace {
std::string point_keys_text(const Study& s, const std::vector<int>& choice) {
  std::vector<std::string> sections;
  std::map<std::string, std::string> lines;
  auto add = [&](const std::string& sec, const std::string& key, const std::string& value) {
    if (!lines.count(sec)) sections.push_back(sec);
    lines[sec] += key + " = " + value + "\n";
  };
  for (const auto& kv : s.fixed) add(kv.section, kv.key, kv.value);
  for (std::size_t k = 0; k < s.vary.size(); ++k)
    if (choice[k] >= 0) add(s.vary[k].section, s.vary[k].key, s.vary[k].values[choice[k]]);
  std::string t;
  for (const auto& sec : sections) t += "[" + sec + "]\n" + lines[sec];
  return t;
}
}  // namespace

std::vector<StudyPoint> study_points(const Study& s) {
  std::vector<std::vector<int>> choices;
  const std::size_t nk = s.vary.size();
  if (s.grid) {
    std::vector<int> c(nk, 0);
    for (bool more = true; more;) {
      choices.push_back(c);
      more = false;
      for (std::size_t k = nk; k-- > 0;) {  // the last key fastest
        if (++c[k] < static_cast<int>(s.vary[k].values.size())) { more = true; break; }
        c[k] = 0;
      }
    }
  } else {
    for (std::size_t k = 0; k < nk; ++k)
      for (std::size_t v = 0; v < s.vary[k].values.size(); ++v) {
        std::vector<int> c(nk, -1);
        c[k] = static_cast<int>(v);
        choices.push_back(c);
      }
  }
  const int width = choices.size() >= 100 ? 3 : 2;
  std::vector<StudyPoint> out;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    StudyPoint p;
    std::string num = std::to_string(i + 1);
    p.name = "p" + std::string(std::max(0, width - static_cast<int>(num.size())), '0') + num;
    p.choice = choices[i];
    for (std::size_t k = 0; k < nk; ++k)
      if (p.choice[k] >= 0) p.label += (p.label.empty() ? "" : ", ") + s.vary[k].name() + " = " + s.vary[k].values[p.choice[k]];
    p.keys_text = point_keys_text(s, p.choice);
    out.push_back(std::move(p));
  }
  return out;
}

namespace {

// ---- The study folder ----

fs::path study_dir(const StudyRequest& req) {
  return req.out.empty() ? fs::path("out") / "study" / req.file.stem() : req.out;
}

// DIR/study.toml (the file as given) and DIR/study.json (the binary and every point's keys and folder). A
// folder that holds another study is refused: a study resumes only its own points.
void write_provenance(const fs::path& dir, const Study& s, const std::vector<StudyPoint>& points) {
  const fs::path copy = dir / "study.toml";
  if (fs::exists(copy) && read_file(copy) != s.text)
    throw SceneError(dir.string() + " holds another study (" + copy.string() + " differs from " + s.file.string() +
                     "); give another --out, or the same file to resume it");
  fs::create_directories(dir / "points");
  write_file_atomic(copy, s.text);
  nlohmann::json j;
  j["format"] = "millviz study", j["format_version"] = 1;
  j["millviz_version"] = MILLVIZ_VERSION, j["git_revision"] = MILLVIZ_GIT_REVISION, j["binary_sha256"] = binary_digest();
  j["study_file"] = s.file.string(), j["study_sha256"] = sha256_hex(s.text);
  j["runs"] = s.runs, j["seeds"] = s.seeds, j["readings"] = s.readings, j["grid"] = s.grid;
  for (const auto& p : points) j["points"].push_back({{"name", p.name}, {"label", p.label}, {"keys", p.keys_text}, {"folder", "points/" + p.name}});
  write_file_atomic(dir / "study.json", j.dump(2) + "\n");
}

EnsembleRequest point_request(const StudyRequest& req, const Study& s, const StudyPoint& p, const fs::path& dir) {
  EnsembleRequest e;
  e.scenes = s.runs, e.seeds = s.seeds, e.readings = s.readings;
  e.jobs = req.jobs, e.threads = req.threads, e.progress = req.progress, e.cache = req.cache;
  e.out = dir / "points" / p.name;
  e.keys = {s.file.string(), p.keys_text};
  if (req.slurm) e.plan_only = true, e.slurm = req.slurm, e.submit = req.submit;
  return e;
}

// ---- Collecting the points ----

struct PointClaims {
  const StudyPoint* point;
  std::vector<ClaimRow> rows;
};

const ClaimValue* primary_of(const ClaimRow& r) {
  for (const auto& v : r.values)
    if (v.primary) return &v;
  return r.values.empty() ? nullptr : &r.values.front();
}

const ClaimRow* find_row(const PointClaims& pc, const std::string& id, const std::string& reading) {
  for (const auto& r : pc.rows)
    if (r.id == id && r.reading == reading) return &r;
  return nullptr;
}

std::string csv_number(double v) { return std::isfinite(v) ? fmt(v) : ""; }

void write_csv(const fs::path& dir, const Study& s, const std::vector<PointClaims>& pcs) {
  std::ostringstream o;
  o << "point,label";
  for (const auto& k : s.vary) o << ',' << csv_field(k.name());
  o << ",claim,reading,definition,primary,value,lo,hi,n,verdict\n";
  for (const auto& pc : pcs)
    for (const auto& c : s.claims)
      for (const auto& rd : s.readings) {
        const ClaimRow* row = find_row(pc, c.id, rd);
        if (!row) continue;
        for (const auto& v : row->values) {
          o << pc.point->name << ',' << csv_field(pc.point->label);
          for (std::size_t k = 0; k < s.vary.size(); ++k) o << ',' << (pc.point->choice[k] >= 0 ? csv_field(s.vary[k].values[pc.point->choice[k]]) : "");
          o << ',' << c.id << ',' << rd << ',' << csv_field(v.definition) << ',' << (v.primary ? "true" : "false") << ',' << csv_number(v.value) << ','
            << csv_number(v.lo) << ',' << csv_number(v.hi) << ',' << v.n << ',' << csv_field(v.verdict) << '\n';
        }
      }
  write_file_atomic(dir / "study.csv", o.str());
}

// Whether the prior outcome holds at a point's primary value.
bool prior_met(const StudyClaim& c, const ClaimValue& v) {
  if (c.explains == "agrees") return v.verdict == "agrees";
  return std::isfinite(v.value) && v.value >= c.lo && v.value <= c.hi;
}

std::string prior_text(const StudyClaim& c) {
  return c.explains == "agrees" ? "the primary verdict agrees at a point"
                                : "the median lies in [" + fmt_sig(c.lo) + ", " + fmt_sig(c.hi) + "] at a point";
}

void md_priors(std::ostringstream& o, const Study& s, const std::vector<PointClaims>& pcs) {
  o << "\n## Priors and outcomes\n\nEach claim's outcome that counts as \"explains the difference\", as the study file stated it before "
       "the study ran, and the points where it holds (primary definition).\n\n| claim | reading | prior | met | at |\n|---|---|---|---|---|\n";
  for (const auto& c : s.claims)
    for (const auto& rd : s.readings) {
      std::string at;
      for (const auto& pc : pcs)
        if (const ClaimRow* r = find_row(pc, c.id, rd))
          if (const ClaimValue* v = primary_of(*r); v && prior_met(c, *v)) at += (at.empty() ? "" : "; ") + pc.point->label;
      o << "| " << c.id << " | " << rd << " | " << prior_text(c) << (c.why.empty() ? "" : " (" + c.why + ")") << " | "
        << (at.empty() ? "no" : "yes") << " | " << (at.empty() ? "–" : at) << " |\n";
    }
}

void md_tables(std::ostringstream& o, const Study& s, const std::vector<PointClaims>& pcs) {
  for (const auto& c : s.claims) {
    const ClaimRow* any = nullptr;
    for (const auto& pc : pcs)
      for (const auto& rd : s.readings) any = any ? any : find_row(pc, c.id, rd);
    o << "\n## " << c.id << (any ? ": " + any->claim : std::string()) << "\n\n";
    if (any) o << "The paper: \"" << any->quote << "\" (" << any->where << "). Rule: " << any->rule << "\n\n";
    o << "| point | keys | reading | primary: median [2.5, 97.5 %] | verdict | other definitions |\n|---|---|---|---|---|---|\n";
    for (const auto& pc : pcs)
      for (const auto& rd : s.readings) {
        const ClaimRow* r = find_row(pc, c.id, rd);
        if (!r || r->values.empty()) continue;
        const ClaimValue* p = primary_of(*r);
        std::string others;
        for (const auto& v : r->values)
          if (&v != p) others += (others.empty() ? "" : "<br>") + v.definition + ": " + v.text + "; " + v.verdict;
        o << "| " << pc.point->name << " | " << pc.point->label << " | " << rd << " | " << p->text << " | " << p->verdict << " | "
          << (others.empty() ? "–" : others) << " |\n";
      }
  }
}

void write_md(const fs::path& dir, const Study& s, const std::vector<PointClaims>& pcs) {
  std::ostringstream o;
  o << "# Study: " << s.description << "\n\nStudy file: `study.toml` (a copy of " << s.file.string() << "); millviz " MILLVIZ_VERSION " ("
    << MILLVIZ_GIT_REVISION << "), binary sha256 " << binary_digest().substr(0, 16) << "… (study.json). Runs: ";
  for (const auto& r : s.runs) o << r << ' ';
  o << "; seeds 1–" << s.seeds << "; readings: ";
  for (const auto& r : s.readings) o << r << ' ';
  o << "; " << (s.grid ? "every combination of the varied keys" : "one key at a time, the others at the scenes' values") << ".\n\n| point | keys |\n|---|---|\n";
  for (const auto& pc : pcs) o << "| " << pc.point->name << " | " << pc.point->label << " |\n";
  md_priors(o, s, pcs);
  md_tables(o, s, pcs);
  o << "\nPlots: `plots/<claim>__<key>.png`, .svg, .pdf (dots as underscores): the primary median against the key, band: its 2.5–97.5 % interval over seeds.\n";
  write_file_atomic(dir / "study.md", o.str());
}

// One plot per numeric key and claim: the primary median against the key's value, with its interval.
void write_plots(const fs::path& dir, const Study& s, const std::vector<PointClaims>& pcs) {
  for (std::size_t k = 0; k < s.vary.size(); ++k) {
    if (s.vary[k].numbers.empty()) continue;
    for (const auto& c : s.claims) {
      Figure f;
      f.width_cm = kSingleColumnCm, f.height_cm = 6.5;
      Panel p;
      p.xlabel = markup_escape(s.vary[k].name()), p.ylabel = markup_escape(c.id) + " (primary definition)";
      int colour = 0;
      for (const auto& rd : s.readings) {
        Series line;
        line.label = rd + " reading", line.style = Series::LinePoints, line.colour = colour++;
        for (const auto& pc : pcs) {
          bool on_axis = pc.point->choice[k] >= 0;  // the key's own points: the others at their first value or unset
          for (std::size_t o = 0; o < s.vary.size(); ++o) on_axis = on_axis && (o == k || pc.point->choice[o] <= 0);
          const ClaimRow* r = on_axis ? find_row(pc, c.id, rd) : nullptr;
          const ClaimValue* v = r ? primary_of(*r) : nullptr;
          if (!v || !std::isfinite(v->value)) continue;
          line.x.push_back(s.vary[k].numbers[pc.point->choice[k]]), line.y.push_back(v->value);
          line.y_lo.push_back(std::isfinite(v->lo) ? v->lo : v->value), line.y_hi.push_back(std::isfinite(v->hi) ? v->hi : v->value);
        }
        if (!line.x.empty()) p.series.push_back(std::move(line));
      }
      if (p.series.empty()) continue;
      const auto [x0, x1] = std::minmax_element(s.vary[k].numbers.begin(), s.vary[k].numbers.end());
      const double pad = 0.05 * (*x1 - *x0 > 0 ? *x1 - *x0 : std::max(std::abs(*x0), 1e-12));
      p.xmin = *x0 - pad, p.xmax = *x1 + pad;
      if (c.explains == "value_in")  // the prior's range, dashed
        for (double y : {c.lo, c.hi}) p.series.push_back({y == c.lo ? "prior range" : "", {p.xmin, p.xmax}, {y, y}, Series::Line, 7, true, {}, {}});
      f.panels.push_back(std::move(p));
      f.caption = c.id + " against " + s.vary[k].name() + "; line: median over seeds, band: 2.5\u201397.5 %.";
      std::string stem = c.id + "__" + s.vary[k].name();
      std::replace(stem.begin(), stem.end(), '.', '_');  // a dot would read as the file's extension (14.6, section.key)
      write_figure(f, dir / "plots" / stem);
    }
  }
}

std::vector<PointClaims> collect_points(const fs::path& dir, const std::vector<StudyPoint>& points) {
  std::vector<PointClaims> pcs;
  for (const auto& p : points) {
    const fs::path f = dir / "points" / p.name / "claims.json";
    if (!fs::exists(f)) throw std::runtime_error(f.string() + ": point " + p.name + " is not collected; run the study again to resume it");
    pcs.push_back({&p, read_claims_json(f)});
  }
  return pcs;
}

}  // namespace

int study_command(const StudyRequest& req) {
  const Study s = read_study(req.file);
  const std::vector<StudyPoint> points = study_points(s);
  const fs::path dir = study_dir(req);
  write_provenance(dir, s, points);
  int status = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::fprintf(stderr, "study: point %zu of %zu (%s): %s\n", i + 1, points.size(), points[i].name.c_str(), points[i].label.c_str());
    const EnsembleRequest e = point_request(req, s, points[i], dir);
    const int st = req.slurm ? ensemble_command(e) : run_ensemble(e).status;
    status = std::max(status, st);
  }
  if (req.slurm) {
    std::printf("study: %zu points planned under %s/points/; once their jobs ran: millviz study %s --out %s collects them\n", points.size(),
                dir.string().c_str(), req.file.string().c_str(), dir.string().c_str());
    return status;
  }
  fs::create_directories(dir / "plots");
  const std::vector<PointClaims> pcs = collect_points(dir, points);
  write_csv(dir, s, pcs);
  write_md(dir, s, pcs);
  write_plots(dir, s, pcs);
  std::printf("study: %zu points; %s/study.md, study.csv, plots/\n", points.size(), dir.string().c_str());
  return status;
}

}  // namespace millviz
