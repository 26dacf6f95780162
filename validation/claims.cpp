// The claims table (validation/claims.h). Each claim_* function is one row: the paper's words, where they
// stand, the definitions (primary first) and the rule. Intervals over seeds are the 2.5 and 97.5 %
// empirical quantiles (type 7) of the seeds' values: the spread of single realisations, of which a paper
// run is one draw.
#include "constants.h"
#include "claims.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "contact.h"
#include "simulation.h"
#include "io.h"
#include "jmak.h"
#include "run_folder.h"
#include "stats.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

double opt(const nlohmann::json& j, const char* key) { return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN; }

std::string f(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}
// A time [s] or a percentage of one, or "not reached" / "-" where it is not a number.
std::string sec(double t) { return std::isfinite(t) ? f("%.3f s", t) : std::string("not reached"); }
std::string pct(double r) { return std::isfinite(r) ? f("%.0f %%", 100 * r) : std::string("-"); }

}  // namespace

RunRecord read_run_record(const Scene& scene, const std::string& run, int seed, const fs::path& dir) {
  RunRecord r;
  r.run = run, r.reading = scene.reading, r.seed = seed, r.scene = scene, r.dir = dir;
  r.t01_s = r.t05_s = r.t09_s = r.t_first_s = kNaN;
  const auto m = nlohmann::json::parse(read_file(dir / run_files::kManifest));
  r.simulated_s = m.value("simulated_time_s", 0.0);
  if (m.contains("reaction")) {
    const auto& rj = m["reaction"];
    r.t01_s = opt(rj, "t_alpha_cum_0.1_s"), r.t05_s = opt(rj, "t_alpha_cum_0.5_s"), r.t09_s = opt(rj, "t_alpha_cum_0.9_s");
    r.alpha_cum_final = rj.value("alpha_cum_final", 0.0);
    r.ignited = rj.value("ignited", 0);
    if (rj.contains("ignition") && rj["ignition"].value("particle", -1) >= 0) r.t_first_s = rj["ignition"].value("t_s", kNaN);
  }
  if (fs::exists(dir / run_files::kIgnition))
    for (const auto& row : read_csv_table(dir / run_files::kIgnition).column("t_ig_s")) r.t_ig_s.push_back(row);
  if (fs::exists(dir / run_files::kImpacts)) {
    const CsvTable t = read_csv_table(dir / run_files::kImpacts);
    const auto& wall = t.text_column("wall");
    const auto ts = t.column("t_start_s"), vin = t.column("normal_speed_m_s"), ke0 = t.column("ke_before_J"), ke1 = t.column("ke_after_J");
    const auto vout = t.has("normal_speed_after_m_s") ? t.column("normal_speed_after_m_s") : std::vector<double>(ts.size(), kNaN);
    for (std::size_t k = 0; k < ts.size(); ++k)
      r.impacts.push_back({ts[k], wall_index(wall[k]), vin[k], vout[k], ke0[k], ke1[k]});
  }
  if (fs::exists(dir / run_files::kCompactness)) {
    const CsvTable t = read_csv_table(dir / run_files::kCompactness);
    r.c_t_s = t.column("t_s"), r.near1 = t.column("near_wall_fraction"), r.extent_m = t.column("x_extent90_m");
    if (t.has("near_wall2_fraction")) r.near2 = t.column("near_wall2_fraction"), r.contact = t.column("wall_contact_fraction");
  }
  return r;
}

namespace {

// The seeds of one reading: run name -> seed -> record.
using Runs = std::map<std::string, std::map<int, const RunRecord*>>;

// The median and interval over seeds, with the sample they are taken over.
struct Stat : SeedInterval {
  std::vector<double> values;  // per seed (NaN dropped; +inf: not reached)
};
// The claims' intervals need two seeds: with one, the value and no interval.
Stat stat(const std::vector<double>& v) {
  Stat s;
  static_cast<SeedInterval&>(s) = seed_interval(v);
  if (s.n < 2) s.lo = s.hi = kNaN;
  for (double x : v)
    if (!std::isnan(x)) s.values.push_back(x);
  return s;
}

// "value [lo, hi]" with the printf format of one number; the interval only over two or more seeds.
std::string with_interval(const Stat& s, const char* num, double scale = 1) {
  if (s.n == 0) return "none";
  std::string t = f(num, scale * s.median);
  if (s.n > 1) t += " [" + f(num, scale * s.lo) + ", " + f(num, scale * s.hi) + "]";
  return t;
}

ClaimValue value_of(const std::string& definition, bool primary, const Stat& s, std::string text, std::string verdict) {
  return {definition, primary, s.median, s.lo, s.hi, s.n, std::move(text), std::move(verdict), s.values};
}

// "about X": within 10 % of X.
std::string about(const Stat& s, double x) {
  if (s.n == 0) return "not shown";
  return std::abs(s.median - x) <= 0.1 * x ? "agrees" : "differs";
}
const char* kSingle = "single realisation";

// Per seed, the longest run on the trajectory of frequency nu (the trajectory is shared; the longest has
// the most of it).
std::map<int, const RunRecord*> longest_at(const std::vector<const RunRecord*>& rs, double nu) {
  std::map<int, const RunRecord*> by;
  for (const RunRecord* r : rs) {
    if (r->scene.frequency_hz != nu) continue;
    const RunRecord*& l = by[r->seed];
    if (!l || r->simulated_s > l->simulated_s) l = r;
  }
  return by;
}

double relax_s(const RunRecord& r) { return r.scene.relaxation_periods * r.scene.period_s(); }
std::string hz(double nu) { return f("%g Hz", nu); }

ClaimRow impacts_row(const std::map<int, const RunRecord*>& seeds, double nu) {
  ClaimRow c{"impacts_per_swing_" + f("%g", nu), "ball impacts with the bases (" + hz(nu) + ")",
             "On the average, the ball undergoes two main impacts with the reactor bases per cycle of the reactor swing. "
             "Therefore, ball impact frequency is twice the frequency of the reactor swing",
             "Sec. 2, paragraph \"The ball has a disordering effect\"; Conclusions: \"two main impacts per cycle of the reactor "
             "swing within the whole range of reactor swing frequency explored\"",
             "a main impact: ball-base, arriving at >= 0.5 m/s, after relaxation; \"about two\": the median over seeds within "
             "2 +- 10 %", "", {}, ""};
  std::vector<double> alt, cross;
  for (const auto& [seed, r] : seeds) {
    const double T = r->scene.period_s(), swings = (r->simulated_s - relax_s(*r)) / T;
    if (swings < 0.5) continue;
    alt.push_back(main_impacts_alternations(r->impacts, relax_s(*r)) / swings);
    cross.push_back(main_impacts_crossings(r->impacts, relax_s(*r)) / swings);
  }
  const Stat a = stat(alt), x = stat(cross);
  c.values.push_back(value_of("alternations between the two bases", true, a, with_interval(a, "%.2f") + " per swing", about(a, 2)));
  c.values.push_back(value_of("every main impact (rebounds on one base included)", false, x, with_interval(x, "%.2f") + " per swing", about(x, 2)));
  return c;
}

ClaimRow restitution_row(const std::map<int, const RunRecord*>& seeds) {
  ClaimRow c{"restitution", "effective restitution of the ball (14.6 Hz)",
             "Compressed between the surfaces of ball and reactor, they absorb part of the mechanical energy of the impact, thus "
             "softening the collision elasticity ... the ball undergoes partially elastic impacts that can be approximately described "
             "by a restitution coefficient of about 0.5",
             "Sec. 2, paragraph \"The ball has a disordering effect\"",
             "per seed the median over its main impacts; \"about 0.5\": the median over seeds within 0.5 +- 10 %", "", {}, ""};
  std::vector<double> en, ee;
  const Scene* s = nullptr;
  for (const auto& [seed, r] : seeds) {
    s = &r->scene;
    en.push_back(quantile(restitution_normal(r->impacts, relax_s(*r)), 0.5));
    ee.push_back(quantile(restitution_energy(r->impacts, relax_s(*r)), 0.5));
  }
  const Stat a = stat(en), b = stat(ee);
  c.values.push_back(value_of("normal velocity entering and leaving the impact gap, v_out / v_in", true, a, with_interval(a, "%.2f"), about(a, 0.5)));
  c.values.push_back(value_of("kinetic energy, sqrt(KE_after / KE_before)", false, b, with_interval(b, "%.2f"), about(b, 0.5)));
  if (s) {
    const ContactSet& bw = s->pair[static_cast<int>(PairClass::BallWall)];
    const double em = analyse_contact(bw.kappa_kg_s2, bw.gamma_kg_s, s->ball_mass_kg, s->dt_s).restitution;
    const double eh = analyse_contact(bw.kappa_kg_s2, bw.gamma_kg_s, 0.5 * s->ball_mass_kg, s->dt_s).restitution;
    c.note = f("the ball-wall kappa, gamma alone give e = %.3f for m_eff = m (the ball against a wall) and %.3f for m_eff = m/2 "
               "(the mass they were designed for): 0.5 is the parameters' design target", em, eh);
  }
  return c;
}

// Ignitions after the first of Figure 5's runs (4, 6, 10, 13), per seed pooled over those runs.
ClaimRow bursts_row(const Runs& runs) {
  ClaimRow c{"bursts_at_inversions", "ignitions at or near the inversion points (Figure 5's runs 4, 6, 10, 13)",
             "a significant number of new particles are ignited in correspondence of the inversion points of the reactor swing ... "
             "or close to them. Accordingly ... ignition of individual particles takes place in bursts, mostly related to the "
             "contractions that the granular body undergoes periodically",
             "Sec. 2, paragraph \"According to general expectations\" (Figure 5)",
             "share of the ignitions (after the first) whose phase lies in the window; agrees when the 2.5 % quantile over seeds "
             "exceeds the share uniform timing gives", "", {}, ""};
  std::map<int, std::vector<double>> by_seed;
  double half = kNaN;
  for (const char* n : {"run04", "run06", "run10", "run13"}) {
    if (!runs.count(n)) continue;
    for (const auto& [seed, r] : runs.at(n)) {
      half = 0.5 * r->scene.period_s();
      for (double t : r->t_ig_s)
        if (t != r->t_first_s) by_seed[seed].push_back(t);
    }
  }
  if (by_seed.empty()) {
    c.values.push_back({"window from 0.1 before to 0.3 after an inversion", true, kNaN, kNaN, kNaN, 0, "no run of Figure 5", "not shown"});
    return c;
  }
  std::vector<long> pooled(20, 0);
  long all = 0;
  for (const auto& [seed, t] : by_seed) {
    const auto h = phase_histogram(t, half, 20, kNaN);
    for (std::size_t k = 0; k < h.size(); ++k) pooled[k] += h[k], all += h[k];
  }
  struct Window {
    const char* name;
    double lo, hi;
    bool primary;
  };
  for (const Window w : {Window{"window from 0.1 before to 0.3 after an inversion (the contraction that follows the reversal)", -0.1, 0.3, true},
                         Window{"window of +-0.1 of a half swing around an inversion", -0.1, 0.1, false}}) {
    std::vector<double> share;
    for (const auto& [seed, t] : by_seed) share.push_back(share_in_phase_window(t, half, w.lo, w.hi, kNaN));
    const Stat s = stat(share);
    const double uniform = w.hi - w.lo;
    const std::string verdict = s.n == 0 ? "not shown" : (s.n < 2 ? kSingle : (s.lo > uniform ? "agrees" : "differs"));
    c.values.push_back(value_of(w.name, w.primary, s, with_interval(s, "%.1f", 100) + f(" %% (uniform timing %.0f %%)", 100 * uniform), verdict));
  }
  c.note = f("phase-resolved rate over the half swing (20 bins, %.0f ignitions): peak at phase %.3f of a half swing after an "
             "inversion (0.5 = maximum vial velocity), %.1f times the uniform rate",
             static_cast<double>(all), peak_phase(pooled), all ? 20.0 * *std::max_element(pooled.begin(), pooled.end()) / all : kNaN);
  return c;
}

// t(alpha_cum = 0.5) of one run over the seeds, from t = 0 or from the first ignition, with its 2.5-97.5 %
// interval: with all_seeds a seed that never reaches 0.5 counts as later than every other (+inf), so the
// median and the bounds can be +inf ("not reached"); otherwise over the seeds that reach it.
Stat t05_stat(const Runs& runs, const std::string& run, bool from_ignition, bool all_seeds) {
  std::vector<double> t;
  if (runs.count(run))
    for (const auto& [seed, r] : runs.at(run)) {
      const double v = from_ignition ? r->t05_s - r->t_first_s : r->t05_s;
      if (std::isfinite(v)) t.push_back(v);
      else if (all_seeds) t.push_back(std::numeric_limits<double>::infinity());
    }
  Stat s;
  s.n = static_cast<int>(t.size());
  if (t.empty()) return s;
  std::sort(t.begin(), t.end());
  auto q = [&](double p) {  // type 7 with +inf allowed: inf once an order statistic it interpolates to is inf
    const double h = (static_cast<double>(t.size()) - 1) * p;
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, t.size() - 1);
    const double w = h - static_cast<double>(lo);
    return w == 0 || t[lo] == t[hi] ? t[lo] : (std::isinf(t[hi]) ? t[hi] : t[lo] + w * (t[hi] - t[lo]));
  };
  s.median = q(0.5);
  if (t.size() > 1) s.lo = q(0.025), s.hi = q(0.975);
  s.values = t;
  return s;
}

struct Definition {
  const char* name;
  bool from_ignition, all_seeds, primary;
};
const Definition kT05Definitions[] = {
    {"t(alpha_cum = 0.5) from the first ignition, median over all seeds (not reached counted as later)", true, true, true},
    {"t(alpha_cum = 0.5) from t = 0, median over all seeds", false, true, false},
    {"t(alpha_cum = 0.5) from the first ignition, median over the seeds that reach it", true, false, false},
};

// Its median [s]; NaN when not reached (or no such run).
double t05_median(const Runs& runs, const std::string& run, bool from_ignition, bool all_seeds) {
  const double m = t05_stat(runs, run, from_ignition, all_seeds).median;
  return std::isinf(m) ? kNaN : m;
}

ClaimRow k_row(const Runs& runs) {
  ClaimRow c{"k_effect", "propagation against k (runs 1, 5, 9)",
             "Most evident effects stem from the variation of the rate constant k ... reaction propagation significantly "
             "accelerates as k increases", "Sec. 2, paragraph \"The variation of simulation parameters\" (Figure 6(a))",
             "agrees when t(alpha_cum = 0.5) falls as k rises and the 2.5-97.5 % intervals of neighbouring k do not overlap", "", {}, ""};
  for (const auto& d : kT05Definitions) {
    // medians and intervals of the same statistic (over all seeds, not reached counted as later, or over
    // the seeds that reach 0.5); a median not reached is later than every reached one (+inf)
    const Stat s1 = t05_stat(runs, "run01", d.from_ignition, d.all_seeds), s5 = t05_stat(runs, "run05", d.from_ignition, d.all_seeds),
               s9 = t05_stat(runs, "run09", d.from_ignition, d.all_seeds);
    const double m1 = s1.median, m5 = s5.median, m9 = s9.median;
    std::string verdict;
    if (s1.n == 0 || s5.n == 0 || s9.n == 0 || std::isinf(m1)) verdict = "not shown";
    else if (s1.n < 2 || s5.n < 2 || s9.n < 2) verdict = kSingle;
    else verdict = m1 < m5 && m5 < m9 && s1.hi < s5.lo && s5.hi < s9.lo ? "agrees" : "differs";
    auto iv = [](const Stat& s) { return s.n > 1 ? " [" + sec(s.lo) + ", " + sec(s.hi) + "]" : std::string(); };
    c.values.push_back({d.name, d.primary, m1, s1.lo, s1.hi, s1.n,
                        sec(m1) + iv(s1) + ", " + sec(m5) + iv(s5) + ", " + sec(m9) + iv(s9) + " (k = 684.5, 68.45, 6.845 1/s)", verdict});
  }
  return c;
}

// "only slightly": t(alpha_cum = 0.5) falls from the first to the second run by less than 25 % of the first.
std::string slight(double a, double b, double& rel) {
  rel = (a - b) / a;
  if (!std::isfinite(rel)) return "not shown";
  return rel > 0 && rel < 0.25 ? "agrees" : (rel <= 0 ? "differs (no acceleration)" : "differs (stronger than slightly)");
}

ClaimRow nu_row(const Runs& runs) {
  ClaimRow c{"nu_effect", "propagation against nu (runs 16, 1, 2)",
             "The frequencies of the reactor swing, nu, and the ignition distance, d_ig, are much less influential than the minimum "
             "threshold ... It can be seen from Figures 6(b) and 6(c) that reaction propagation accelerates only slightly as nu and d_ig increase",
             "Sec. 2, paragraph \"The frequencies of the reactor swing\" (Figure 6(b))",
             "\"only slightly\": t(alpha_cum = 0.5) at 21.6 Hz earlier than at 11.6 Hz by less than 25 %", "", {}, ""};
  for (const auto& d : kT05Definitions) {
    const double a = t05_median(runs, "run16", d.from_ignition, d.all_seeds), m = t05_median(runs, "run01", d.from_ignition, d.all_seeds),
                 b = t05_median(runs, "run02", d.from_ignition, d.all_seeds);
    double rel = kNaN;
    const std::string v = slight(a, b, rel);
    c.values.push_back({d.name, d.primary, rel, kNaN, kNaN, static_cast<int>(runs.count("run16") ? runs.at("run16").size() : 0),
                        sec(a) + ", " + sec(m) + ", " + sec(b) + " (11.6, 14.6, 21.6 Hz), " + pct(rel) + " earlier at 21.6 Hz", v});
  }
  return c;
}

ClaimRow d_ig_row(const Runs& runs) {
  ClaimRow c{"d_ig_effect", "propagation against d_ig (runs 4, 1 at 14.6 Hz; 3, 2 at 21.6 Hz)",
             "reaction propagation accelerates only slightly as nu and d_ig increase",
             "Sec. 2, paragraph \"The frequencies of the reactor swing\" (Figure 6(c))",
             "\"only slightly\": t(alpha_cum = 0.5) at d_ig = 7e-4 m earlier than at 7e-5 m by less than 25 %, at both frequencies", "", {}, ""};
  for (const auto& d : kT05Definitions) {
    double r14 = kNaN, r21 = kNaN;
    const double a4 = t05_median(runs, "run04", d.from_ignition, d.all_seeds), a1 = t05_median(runs, "run01", d.from_ignition, d.all_seeds);
    const double a3 = t05_median(runs, "run03", d.from_ignition, d.all_seeds), a2 = t05_median(runs, "run02", d.from_ignition, d.all_seeds);
    const std::string v14 = slight(a4, a1, r14), v21 = slight(a3, a2, r21);
    const std::string v = v14 == "not shown" || v21 == "not shown" ? "not shown" : (v14 == "agrees" && v21 == "agrees" ? "agrees" : "differs");
    c.values.push_back({d.name, d.primary, r14, kNaN, kNaN, static_cast<int>(runs.count("run04") ? runs.at("run04").size() : 0),
                        "14.6 Hz: " + sec(a4) + ", " + sec(a1) + " (" + pct(r14) + " earlier); 21.6 Hz: " + sec(a3) + ", " + sec(a2) + " (" + pct(r21) + " earlier)", v});
  }
  return c;
}

// The run (name) of `runs` whose scene has these Table 1 parameters [Hz, 1/s, m, -] (within a relative 1e-9)
// and, when `horizon_s` > 0, that horizon [s]; with several, the longest horizon (a companion scene of a
// longer max_time_s beside the embedded one). Empty: none.
bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }
std::string run_with(const Runs& runs, double nu, double k, double d_ig, double alpha_min, double horizon_s = 0) {
  std::string best;
  double horizon = -1;
  for (const auto& [name, seeds] : runs) {
    const Scene& s = seeds.begin()->second->scene;
    if (has_table1_parameters(s, nu, k, d_ig, alpha_min) && (horizon_s <= 0 || same(s.max_time_s, horizon_s)) && s.max_time_s > horizon)
      best = name, horizon = s.max_time_s;
  }
  return best;
}

// |ln(t05(a) / t05(b))|, the size of a parameter's effect on t(alpha_cum = 0.5) (medians over all seeds, not
// reached counted as later): NaN when a median is missing or both are not reached, +inf when one is.
double log_effect(const Runs& runs, const std::string& a, const std::string& b, bool from_ignition) {
  if (a.empty() || b.empty()) return kNaN;
  const double ta = t05_stat(runs, a, from_ignition, true).median, tb = t05_stat(runs, b, from_ignition, true).median;
  if (!(ta > 0) || !(tb > 0) || (std::isinf(ta) && std::isinf(tb))) return kNaN;
  return std::abs(std::log(ta / tb));
}

// Primary (docs/claims.md "α_min's effect, measured"): alpha_min 0.3 -> 0.05 at run 1's base (run 1 and its companion
// scene validation/scenes/run01_alpha_min_0.05.toml, replayed on run 1's trajectories) against nu 11.6 -> 21.6 Hz
// (runs 16, 2) and d_ig 7e-5 -> 7e-4 m (runs 4/1, 3/2), each as |ln| of the ratio of t(alpha_cum = 0.5) medians.
// "much more influential": alpha_min's at least twice the larger of the other two.
ClaimValue alpha_min_at_run1(const Runs& runs, bool from_ignition, bool primary) {
  const std::string r1 = run_with(runs, 14.6, 684.5, 7e-4, 0.3), c1 = run_with(runs, 14.6, 684.5, 7e-4, 0.05);
  const std::string r2 = run_with(runs, 21.6, 684.5, 7e-4, 0.3), r3 = run_with(runs, 21.6, 684.5, 7e-5, 0.3);
  const std::string r4 = run_with(runs, 14.6, 684.5, 7e-5, 0.3), r16 = run_with(runs, 11.6, 684.5, 7e-4, 0.3);
  const double ea = log_effect(runs, r1, c1, from_ignition), en = log_effect(runs, r16, r2, from_ignition);
  const double e41 = log_effect(runs, r4, r1, from_ignition), e32 = log_effect(runs, r3, r2, from_ignition);
  const double ed = std::isnan(e41) || std::isnan(e32) ? kNaN : std::max(e41, e32);  // both pairs needed
  const char* def = from_ignition ? "effect = abs(ln) of the ratio of t(alpha_cum = 0.5) medians from the first ignition, over all seeds: "
                                    "alpha_min 0.3 -> 0.05 at run 1's base against nu 11.6 -> 21.6 Hz and d_ig 7e-5 -> 7e-4 m"
                                  : "the same from t = 0";
  const int n = c1.empty() ? 0 : static_cast<int>(runs.at(c1).size());
  if (c1.empty()) return {def, primary, kNaN, kNaN, kNaN, 0, "run 1 at alpha_min = 0.05 (validation/scenes/run01_alpha_min_0.05.toml) not run", "not shown"};
  const double other = std::isnan(en) || std::isnan(ed) ? kNaN : std::max(en, ed), ratio = ea / other;
  auto e = [](double x) { return std::isnan(x) ? std::string("-") : (std::isinf(x) ? std::string("inf") : f("%.2f", x)); };
  const std::string text = "alpha_min " + e(ea) + " (t05 " + sec(t05_median(runs, r1, from_ignition, true)) + " -> " +
                           sec(t05_median(runs, c1, from_ignition, true)) + "), nu " + e(en) + ", d_ig " + e(ed) + ": " +
                           (std::isfinite(ratio) ? f("%.1f", ratio) + " times the larger" : std::string("ratio ") + e(ratio));
  // not shown without every effect, or when alpha_min's and the larger other are both infinite (no ratio)
  const std::string verdict = std::isnan(ratio) ? "not shown" : (n < 2 ? kSingle : (ea >= 2 * other ? "agrees" : "differs"));
  return {def, primary, ratio, kNaN, kNaN, n, text, verdict};
}

// The paper's own pair, runs 14 and 15 (k = 0.06845 1/s): alpha_cum at the horizon. nu and d_ig were not varied
// at this k, so there is nothing to compare it with; and before run 14's window opens (tau(0.3) after an
// ignition) the pair shows nothing.
ClaimValue alpha_min_runs14_15(const Runs& runs) {
  const std::string a = run_with(runs, 14.6, 0.06845, 7e-5, 0.3);  // run 15 at run 14's horizon: alpha_cum at one time
  const std::string b = a.empty() ? std::string() : run_with(runs, 14.6, 0.06845, 7e-5, 0.05, runs.at(a).begin()->second->scene.max_time_s);
  const char* def = "final alpha_cum of run 14 (alpha_min = 0.3) and run 15 (0.05), k = 0.06845 1/s";
  if (a.empty() || b.empty()) return {def, false, kNaN, kNaN, kNaN, 0, "runs 14 and 15 not run", "not shown"};
  const RunRecord& r = *runs.at(a).begin()->second;
  const double tau = jmak_time(r.scene.rate_constant_per_s, r.scene.avrami_exponent, r.scene.alpha_min);
  std::vector<double> f14, f15;
  bool open = false;  // in some seed, run 14's first window opens within the horizon
  for (const auto& [s, x] : runs.at(a)) f14.push_back(x->alpha_cum_final), open |= std::isfinite(x->t_first_s) && x->t_first_s + tau <= x->scene.max_time_s;
  for (const auto& [s, x] : runs.at(b)) f15.push_back(x->alpha_cum_final);
  const Stat sa = stat(f14), sb = stat(f15);
  return value_of(def, false, sb, with_interval(sa, "%.4f") + " and " + with_interval(sb, "%.4f") +
                      f(" at %.2f s; run 14's window opens %.2f s after an ignition", r.scene.max_time_s, tau),
                  open ? "no comparator (nu and d_ig not varied at this k)" : "not testable at this horizon");
}

ClaimRow alpha_min_row(const Runs& runs) {
  ClaimRow c{"alpha_min_effect", "alpha_min more influential than nu and d_ig (run 1's base; runs 14, 15)",
             "The frequencies of the reactor swing, nu, and the ignition distance, d_ig, are much less influential than the minimum "
             "threshold for individual particle ignition, alpha_min",
             "Sec. 2, paragraph \"The frequencies of the reactor swing\"",
             "agrees when alpha_min's effect on t(alpha_cum = 0.5), |ln| of the ratio 0.3 -> 0.05 at run 1's base, is at least twice "
             "the larger of nu's (11.6 -> 21.6 Hz) and d_ig's (7e-5 -> 7e-4 m)", "", {}, ""};
  c.values.push_back(alpha_min_at_run1(runs, true, true));
  c.values.push_back(alpha_min_at_run1(runs, false, false));
  c.values.push_back(alpha_min_runs14_15(runs));
  return c;
}

ClaimRow run4_row(const Runs& runs) {
  ClaimRow c{"run4_spreads", "run 4 spreads (Figure 5(a))", "Figure 5(a) shows the ignition times of the fourth simulation spreading over the powder",
             "Figure 5 caption", "agrees when at least half the seeds reach alpha_cum = 0.5", "", {}, ""};
  int reach = 0, n = 0;
  if (runs.count("run04"))
    for (const auto& [s, r] : runs.at("run04")) reach += std::isfinite(r->t05_s), ++n;
  const Stat st{n ? static_cast<double>(reach) / n : kNaN, kNaN, kNaN, n};
  c.values.push_back(value_of("seeds reaching alpha_cum = 0.5", true, st, f("%.0f of %.0f seeds", reach, n),
                              n == 0 ? "not shown" : (2 * reach >= n ? "agrees" : "differs")));
  return c;
}

ClaimRow relaxation_row(const std::map<int, const RunRecord*>& seeds) {
  ClaimRow c{"relaxation", "relaxation (14.6 Hz)", "Information about starting conditions is lost within two cycles of the reactor swing",
             "Sec. 2, paragraph \"The initial configuration\"",
             "share of the initial nearest-neighbour pairs (<= 1.05 lattice spacings) still that close at the last snapshot within "
             "two swings; agrees when its 97.5 % quantile over seeds is below 20 %", "", {}, ""};
  std::vector<double> kept;
  double t_rel = -1;
  for (const auto& [seed, r] : seeds) {
    double t = -1;
    for (double s : r->scene.snapshot_times_s)
      if (s > 0 && s <= 2 * r->scene.period_s() + 1e-12) t = std::max(t, s);
    const fs::path s0 = r->dir / run_files::snapshot(0), s1 = r->dir / run_files::snapshot(std::lround(t / r->scene.dt_s));
    if (t <= 0 || !fs::exists(s0) || !fs::exists(s1)) continue;
    kept.push_back(neighbour_pairs_kept(read_vtk_snapshot(s0), {read_vtk_snapshot(s1)}, r->scene.lattice_spacing_m).at(0));
    t_rel = t;
  }
  const Stat s = stat(kept);
  c.values.push_back(value_of("initial neighbour pairs kept", true, s, with_interval(s, "%.1f", 100) + f(" %% at t = %g s", t_rel),
                              s.n == 0 ? "not shown" : (s.n < 2 ? kSingle : (s.hi < 0.2 ? "agrees" : "differs"))));
  return c;
}

ClaimRow walls_row(const std::map<int, const RunRecord*>& seeds) {
  ClaimRow c{"at_walls", "particles at the walls (14.6 Hz)",
             "The vast majority of powder particles simply remain in contact with the reactor walls or quite close to them",
             "Sec. 2, paragraph \"reactor volume but rather occupy\"",
             "per seed the median over time after relaxation of the fraction of particles within the distance; \"vast majority\": "
             "agrees when the 2.5 % quantile over seeds exceeds 0.75", "", {}, ""};
  struct Def {
    const char* name;
    std::vector<double> RunRecord::*col;
    bool primary;
  };
  for (const Def d : {Def{"surface gap to a wall <= one particle diameter", &RunRecord::near1, true},
                      Def{"surface gap <= two diameters", &RunRecord::near2, false}, Def{"in contact with a wall (gap <= 0)", &RunRecord::contact, false}}) {
    std::vector<double> v;
    for (const auto& [seed, r] : seeds)
      if (!(r->*d.col).empty()) v.push_back(median_after(r->c_t_s, r->*d.col, relax_s(*r)));
    const Stat s = stat(v);
    c.values.push_back(value_of(d.name, d.primary, s, with_interval(s, "%.2f"),
                                s.n == 0 ? "not shown" : (s.n < 2 ? kSingle : (s.lo > 0.75 ? "agrees" : "differs"))));
  }
  return c;
}

ClaimRow compact_row(const std::map<int, const RunRecord*>& seeds) {
  ClaimRow c{"compact", "compact granular body (14.6 Hz)",
             "Although individual powder particles undergo intrinsically disordered dynamics, the granular body remains quite compact in "
             "its whole ... it never results in particle configurations spreading across the entire reactor volume",
             "Sec. 2, paragraph \"reactor volume but rather occupy\"",
             "per seed the median over time after relaxation of the x-extent holding the central 90 % of the particles; agrees when "
             "its 97.5 % quantile over seeds is below half the vial length", "", {}, ""};
  std::vector<double> v;
  double half = kNaN;
  for (const auto& [seed, r] : seeds) {
    half = r->scene.half_length_m();
    if (!r->extent_m.empty()) v.push_back(median_after(r->c_t_s, r->extent_m, relax_s(*r)));
  }
  const Stat s = stat(v);
  c.values.push_back(value_of("x-extent of the central 90 %", true, s, with_interval(s, "%.1f", 1e3) + f(" mm (half the vial %.1f mm)", 1e3 * half),
                              s.n == 0 ? "not shown" : (s.n < 2 ? kSingle : (s.hi < half ? "agrees" : "differs"))));
  return c;
}

// Figure 3's three times as phases of the half swing after an inversion (0.5: maximum vial velocity):
// "just passed the point of maximum velocity" 0.55, "between the point of maximum velocity and the
// inversion point" 0.75, and the contraction "shortly after the reactor has started moving in the
// opposite direction", half way from the inversion to the next maximum velocity, 1.25.
ClaimRow figure3_row(const std::map<int, const RunRecord*>& seeds) {
  ClaimRow c{"figure3", "Figure 3: expansion, then contraction (14.6 Hz)",
             "At the lowest time considered, the reactor has just passed the point of maximum velocity ... At the intermediate time "
             "considered, the reactor is between the point of maximum velocity and the inversion point ... The granular body has fully "
             "expanded ... Shortly after the reactor has started moving in the opposite direction ... the granular body progressively "
             "undergoes a contraction", "Sec. 2, paragraph \"The statistical distributions\" (Figure 3)",
             "x-extent of the central 90 % at the three times; agrees when in at least half the seeds it is larger at the second "
             "time than at the first and smaller at the third than at the second", "", {}, ""};
  const double phases[3] = {0.55, 0.75, 1.25};
  std::vector<double> e[2][3];
  int ok[2] = {0, 0}, n[2] = {0, 0};
  std::string scene_phases;
  for (const auto& [seed, r] : seeds) {
    if (r->extent_m.empty()) continue;
    const double half = 0.5 * r->scene.period_s();
    double x[2][3];
    for (int k = 0; k < 3; ++k) x[0][k] = phase_mean(r->c_t_s, r->extent_m, half, relax_s(*r), phases[k], 0.05);
    const auto& ht = r->scene.histogram_times_s;
    const bool has_scene = ht.size() == 3;
    scene_phases.clear();
    for (int k = 0; k < 3 && has_scene; ++k) {  // the compactness row nearest each of the scene's times
      std::size_t best = 0;
      for (std::size_t q = 0; q < r->c_t_s.size(); ++q)
        if (std::abs(r->c_t_s[q] - ht[k]) < std::abs(r->c_t_s[best] - ht[k])) best = q;
      x[1][k] = r->extent_m[best];
      scene_phases += f(k ? ", %.3f" : "%.3f", ht[k] / half - std::floor(ht[0] / half));
    }
    for (int d = 0; d < (has_scene ? 2 : 1); ++d) {
      if (!std::isfinite(x[d][0]) || !std::isfinite(x[d][1]) || !std::isfinite(x[d][2])) continue;  // no sample at a phase
      ++n[d];
      ok[d] += x[d][1] > x[d][0] && x[d][2] < x[d][1];
      for (int k = 0; k < 3; ++k) e[d][k].push_back(x[d][k]);
    }
  }
  const char* names[2] = {"phases 0.55, 0.75, 1.25 of a half swing after an inversion, averaged over every half swing after relaxation",
                          "the scene's three times (one swing)"};
  for (int d = 0; d < 2; ++d) {
    if (d == 1 && n[1] == 0) continue;
    const Stat s{n[d] ? static_cast<double>(ok[d]) / n[d] : kNaN, kNaN, kNaN, n[d]};
    std::string name = names[d];
    if (d == 1) name += " (phases " + scene_phases + ")";
    c.values.push_back(value_of(name, d == 0, s,
                                f("x-extent %.1f, %.1f, %.1f mm (medians over seeds); ", 1e3 * quantile(e[d][0], 0.5), 1e3 * quantile(e[d][1], 0.5),
                                  1e3 * quantile(e[d][2], 0.5)) + f("expanded then contracting in %.0f of %.0f seeds", ok[d], n[d]),
                                n[d] == 0 ? "not shown" : (2 * ok[d] >= n[d] ? "agrees" : "differs")));
  }
  return c;
}

ClaimRow single_particle_row(const Runs& runs) {
  ClaimRow c{"single_particle_time", "single-particle reaction time", "the reaction takes place on a time scale comparable with the period of "
             "the reactor swing, reaching completion in about 6x10^-2 s", "Sec. 2, paragraph \"Once ignited\" (Figure 4(a))",
             "by construction: Eq. (2) inverted at alpha = 0.99, not a measurement", "", {}, ""};
  if (!runs.count("run01")) {
    c.values.push_back({"Eq. (2) at alpha = 0.99", true, kNaN, kNaN, kNaN, 0, "no run 1", "not shown"});
    return c;
  }
  const Scene& s = runs.at("run01").begin()->second->scene;
  const double t = jmak_time(s.rate_constant_per_s, s.avrami_exponent, 0.99);
  c.values.push_back({"Eq. (2) at alpha = 0.99", true, t, kNaN, kNaN, 1, f("%.3f s after ignition (k = %g 1/s, n = %g)", t, s.rate_constant_per_s, s.avrami_exponent),
                      "by construction"});
  return c;
}

std::vector<ClaimRow> claims_of_reading(const std::vector<const RunRecord*>& rs) {
  Runs runs;
  std::set<double> nus;
  for (const RunRecord* r : rs) runs[r->run][r->seed] = r, nus.insert(r->scene.frequency_hz);
  std::vector<ClaimRow> c;
  for (double nu : nus) c.push_back(impacts_row(longest_at(rs, nu), nu));
  const auto at146 = longest_at(rs, 14.6);
  c.push_back(restitution_row(at146));
  c.push_back(bursts_row(runs));
  c.push_back(k_row(runs));
  c.push_back(nu_row(runs));
  c.push_back(d_ig_row(runs));
  c.push_back(alpha_min_row(runs));
  c.push_back(run4_row(runs));
  c.push_back(relaxation_row(at146));
  c.push_back(walls_row(at146));
  c.push_back(compact_row(at146));
  c.push_back(figure3_row(at146));
  c.push_back(single_particle_row(runs));
  for (auto& row : c) {
    row.reading = rs.front()->reading;
    std::set<std::string> verdicts;
    for (const auto& v : row.values)
      if (v.verdict == "agrees" || v.verdict.rfind("differs", 0) == 0) verdicts.insert(v.verdict == "agrees" ? "agrees" : "differs");
    if (verdicts.size() > 1) row.note += std::string(row.note.empty() ? "" : "; ") + "the verdict flips between the definitions";
  }
  return c;
}

}  // namespace

std::vector<double> neighbour_pairs_kept(const SnapshotFile& s0, const std::vector<SnapshotFile>& later, double spacing_m) {
  const double a = 1.05 * spacing_m, a2 = a * a;  // [m] nearest neighbours of the initial lattice
  const std::size_t n = s0.xyz.size() / 3;
  auto close = [&](const SnapshotFile& s, std::size_t i, std::size_t j) {
    const double dx = s.xyz[3 * i] - s.xyz[3 * j], dy = s.xyz[3 * i + 1] - s.xyz[3 * j + 1], dz = s.xyz[3 * i + 2] - s.xyz[3 * j + 2];
    return dx * dx + dy * dy + dz * dz <= a2;
  };
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (close(s0, i, j)) pairs.emplace_back(i, j);
  std::vector<double> shares;
  for (const auto& s1 : later) {
    if (s1.xyz.size() != s0.xyz.size()) throw std::runtime_error("neighbour_pairs_kept: snapshots of different particle counts");
    long kept = 0;
    for (auto [i, j] : pairs) kept += close(s1, i, j);
    shares.push_back(pairs.empty() ? 0 : static_cast<double>(kept) / pairs.size());
  }
  return shares;
}

bool has_table1_parameters(const Scene& s, double nu_hz, double k_per_s, double d_ig_m, double alpha_min) {
  return same(s.frequency_hz, nu_hz) && same(s.rate_constant_per_s, k_per_s) && same(s.ignition_gap_m, d_ig_m) && same(s.alpha_min, alpha_min);
}

const std::vector<std::string>& fixed_claim_ids() {
  static const std::vector<std::string> ids = {"restitution", "bursts_at_inversions", "k_effect", "nu_effect", "d_ig_effect",
                                               "alpha_min_effect", "run4_spreads", "relaxation", "at_walls", "compact",
                                               "figure3", "single_particle_time"};
  return ids;
}

bool is_claim_id(const std::string& id) {
  const std::string impacts = "impacts_per_swing_";
  if (id.rfind(impacts, 0) == 0) {
    char* end = nullptr;
    const std::string nu = id.substr(impacts.size());
    const double v = std::strtod(nu.c_str(), &end);
    return !nu.empty() && end == nu.c_str() + nu.size() && v > 0;
  }
  const auto& f = fixed_claim_ids();
  return std::find(f.begin(), f.end(), id) != f.end();
}

std::vector<ClaimRow> evaluate_claims(const std::vector<RunRecord>& runs) {
  std::map<std::string, std::vector<const RunRecord*>> by;
  for (const auto& r : runs) by[r.reading].push_back(&r);
  std::vector<ClaimRow> out;
  for (const auto& [reading, rs] : by) {
    auto c = claims_of_reading(rs);
    out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

std::string claims_markdown(const std::vector<ClaimRow>& rows) {
  std::vector<std::string> readings;
  for (const auto& r : rows)
    if (std::find(readings.begin(), readings.end(), r.reading) == readings.end()) readings.push_back(r.reading);
  std::ostringstream o;
  o << "| claim | the paper's words | rule |";
  for (const auto& rd : readings) o << ' ' << rd << " reading |";
  o << "\n|---|---|---|";
  for (std::size_t k = 0; k < readings.size(); ++k) o << "---|";
  o << '\n';
  auto cell = [](const ClaimRow& r) {
    std::string s;
    for (const auto& v : r.values)
      s += (s.empty() ? "" : "<br>") + std::string(v.primary ? "**" : "") + v.definition + ": " + v.text + "; " + v.verdict + (v.primary ? "**" : "");
    if (!r.note.empty()) s += "<br>(" + r.note + ")";
    return s;
  };
  std::vector<std::string> ids;
  for (const auto& r : rows)
    if (std::find(ids.begin(), ids.end(), r.id) == ids.end()) ids.push_back(r.id);
  for (const auto& id : ids) {
    const ClaimRow* first = nullptr;
    for (const auto& r : rows)
      if (r.id == id && !first) first = &r;
    o << "| " << first->claim << " | \"" << first->quote << "\" (" << first->where << ") | " << first->rule << " |";
    for (const auto& rd : readings) {
      const ClaimRow* here = nullptr;
      for (const auto& r : rows)
        if (r.id == id && r.reading == rd) here = &r;
      o << ' ' << (here ? cell(*here) : "–") << " |";
    }
    o << '\n';
  }
  return o.str();
}

namespace {
nlohmann::json num_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
double get_num(const nlohmann::json& j, const char* k) { return j.contains(k) && j[k].is_number() ? j[k].get<double>() : kNaN; }
// Per-seed samples: +inf (not reached) as null.
nlohmann::json samples_json(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr));
  return a;
}
std::vector<double> samples_of(const nlohmann::json& v) {
  std::vector<double> out;
  if (v.contains("samples"))
    for (const auto& x : v["samples"]) out.push_back(x.is_number() ? x.get<double>() : std::numeric_limits<double>::infinity());
  return out;
}
}  // namespace

std::string claims_json(const std::vector<ClaimRow>& rows) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const auto& r : rows) {
    nlohmann::ordered_json j;
    j["id"] = r.id, j["claim"] = r.claim, j["quote"] = r.quote, j["where"] = r.where, j["rule"] = r.rule, j["reading"] = r.reading;
    j["note"] = r.note;
    for (const auto& v : r.values)
      j["values"].push_back({{"definition", v.definition}, {"primary", v.primary}, {"value", num_or_null(v.value)},
                             {"lo", num_or_null(v.lo)}, {"hi", num_or_null(v.hi)}, {"n", v.n}, {"text", v.text}, {"verdict", v.verdict},
                             {"samples", samples_json(v.samples)}});
    a.push_back(j);
  }
  return a.dump(1) + "\n";
}

std::vector<ClaimRow> read_claims_json(const fs::path& p) { return read_claims_json_text(read_file(p)); }

std::vector<ClaimRow> read_claims_json_text(const std::string& text) {
  const auto a = nlohmann::json::parse(text);
  std::vector<ClaimRow> rows;
  for (const auto& j : a) {
    ClaimRow r{j.at("id"), j.at("claim"), j.at("quote"), j.at("where"), j.at("rule"), j.at("reading"), {}, j.value("note", "")};
    for (const auto& v : j.at("values"))
      r.values.push_back({v.at("definition"), v.at("primary"), get_num(v, "value"), get_num(v, "lo"), get_num(v, "hi"), v.at("n"),
                          v.at("text"), v.at("verdict"), samples_of(v)});
    rows.push_back(std::move(r));
  }
  return rows;
}

int typical_seed(const std::vector<RunRecord>& runs, const std::string& reading) {
  std::map<std::string, std::map<int, double>> t05;  // run -> seed -> t
  std::set<int> seeds;
  std::set<std::string> table1;  // the embedded Table 1 runs only, not companions such as validation/scenes/
  for (const auto& n : embedded_scene_names())
    if (n.rfind("run", 0) == 0) table1.insert(n);
  for (const auto& r : runs)
    if (r.reading == reading && table1.count(r.run)) t05[r.run][r.seed] = r.t05_s, seeds.insert(r.seed);
  std::map<int, double> score;
  for (int s : seeds) score[s] = 0;
  for (const auto& [run, by] : t05) {
    std::vector<double> v;
    for (const auto& [s, t] : by) v.push_back(t);
    const double med = median_with_unreached(v);
    if (!std::isfinite(med)) continue;  // a run whose median is not reached does not rank the seeds
    for (int s : seeds) {
      const auto it = by.find(s);
      const double t = it == by.end() ? kNaN : it->second;
      score[s] += std::isfinite(t) ? std::abs(std::log(t / med)) : std::numeric_limits<double>::infinity();
    }
  }
  int best = -1;
  for (const auto& [s, sc] : score)
    if (std::isfinite(sc) && (best < 0 || sc < score[best])) best = s;
  return best;
}

}  // namespace millviz
