// The ensemble's statistics (docs/clusters.md): per seed, per run over the seeds, and pooled per
// frequency. Intervals are the 2.5 and 97.5 % empirical quantiles of the seeds' values (type 7): the
// spread of single realisations, which is what a single paper run is one draw of.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "constants.h"
#include "ensemble.h"
#include "io.h"
#include "jmak.h"
#include "plot.h"
#include "run_folder.h"
#include "stats.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

std::string cell(double v) { return std::isfinite(v) ? fmt(v) : std::string(); }

using Stat = SeedInterval;
Stat stat(const std::vector<double>& v) { return seed_interval(v); }

}  // namespace


EnsembleRow read_member(const Scene& s, const std::string& run, const std::string& reading, int seed, const fs::path& dir) {
  EnsembleRow r;
  r.run = run, r.reading = reading, r.seed = seed;
  r.record = read_run_record(s, run, seed, dir);
  const auto m = nlohmann::json::parse(read_file(dir / run_files::kManifest));
  r.end_reason = m.value("end_reason", "");
  r.simulated_s = r.record.simulated_s;
  r.nu_hz = s.frequency_hz, r.k_per_s = s.rate_constant_per_s, r.d_ig_m = s.ignition_gap_m, r.alpha_min = s.alpha_min;
  r.avrami_n = s.avrami_exponent;
  r.period_s = s.period_s();
  r.t01_s = r.record.t01_s, r.t05_s = r.record.t05_s, r.t09_s = r.record.t09_s, r.t_first_s = r.record.t_first_s;
  r.alpha_cum_final = r.record.alpha_cum_final, r.ignited = r.record.ignited;
  if (m.contains("reaction") && m["reaction"].contains("ignition")) r.first_candidates = m["reaction"]["ignition"].value("candidates", 0);
  return r;
}

namespace {

std::string runs_csv(const std::vector<EnsembleRow>& rows) {
  std::ostringstream o;
  o << "reading,seed,run,nu_hz,k_per_s,d_ig_m,alpha_min,t_alpha_cum_0.1_s,t_alpha_cum_0.5_s,t_alpha_cum_0.9_s,"
       "alpha_cum_final,ignited,t_first_ignition_s,first_ignition_candidates,simulated_time_s,end_reason\n";
  for (const auto& r : rows)
    o << r.reading << ',' << r.seed << ',' << r.run << ',' << fmt(r.nu_hz) << ',' << fmt(r.k_per_s) << ',' << fmt(r.d_ig_m) << ','
      << fmt(r.alpha_min) << ',' << cell(r.t01_s) << ',' << cell(r.t05_s) << ',' << cell(r.t09_s) << ',' << fmt(r.alpha_cum_final)
      << ',' << r.ignited << ',' << cell(r.t_first_s) << ',' << r.first_candidates << ',' << fmt(r.simulated_s) << ",\""
      << r.end_reason << "\"\n";
  return o.str();
}

std::string summary_csv(const std::vector<EnsembleRow>& rows) {
  std::map<std::pair<std::string, std::string>, std::vector<const EnsembleRow*>> by;
  for (const auto& r : rows) by[{r.reading, r.run}].push_back(&r);
  std::ostringstream o;
  o << "reading,run,seeds";
  for (const char* q : {"t_alpha_cum_0.1_s", "t_alpha_cum_0.5_s", "t_alpha_cum_0.9_s", "alpha_cum_final", "t_first_ignition_s"})
    o << ',' << q << "_median," << q << "_q2.5," << q << "_q97.5," << q << "_seeds";
  o << ",fraction_reaching_alpha_cum_0.5,fraction_dying_out_below_10_ignitions\n";
  for (const auto& [key, v] : by) {
    std::vector<double> a[5];
    int reach = 0, die = 0;
    for (const EnsembleRow* r : v) {
      a[0].push_back(r->t01_s), a[1].push_back(r->t05_s), a[2].push_back(r->t09_s);
      a[3].push_back(r->alpha_cum_final), a[4].push_back(r->t_first_s);
      reach += std::isfinite(r->t05_s);
      die += dies_out(r->ignited);
    }
    o << key.first << ',' << key.second << ',' << v.size();
    for (const auto& x : a) {
      const Stat s = stat(x);
      o << ',' << cell(s.median) << ',' << cell(s.lo) << ',' << cell(s.hi) << ',' << s.n;
    }
    o << ',' << fmt(static_cast<double>(reach) / v.size()) << ',' << fmt(static_cast<double>(die) / v.size()) << '\n';
  }
  return o.str();
}

// Per reading and frequency, pooled over seeds, from the longest run of each trajectory: main impacts per
// swing (alternations between the bases and every main impact, validation/measures.h), the ball's
// restitution from the normal velocity at the wall over all main impacts; over every run, the ignitions
// (after the first) within 0.1 before to 0.3 after an inversion of a half swing (uniform timing: 40 %).
std::string pooled_csv(const std::vector<EnsembleRow>& rows) {
  std::map<std::pair<std::string, double>, std::map<int, const EnsembleRow*>> longest;
  std::map<std::pair<std::string, double>, std::vector<double>> t_ig;
  std::map<std::pair<std::string, double>, double> half;
  for (const auto& r : rows) {
    const EnsembleRow*& l = longest[{r.reading, r.nu_hz}][r.seed];
    if (!l || r.simulated_s > l->simulated_s) l = &r;
    half[{r.reading, r.nu_hz}] = 0.5 * r.period_s;
    auto& t = t_ig[{r.reading, r.nu_hz}];
    for (double x : r.record.t_ig_s)
      if (x != r.t_first_s) t.push_back(x);
  }
  std::ostringstream o;
  o << "reading,nu_hz,seeds,main_impacts_per_swing_median,main_impacts_per_swing_q2.5,main_impacts_per_swing_q97.5,"
       "main_impacts_crossings_per_swing_median,restitution_normal_median,restitution_normal_q2.5,restitution_normal_q97.5,"
       "main_impacts,ignitions_after_inversion_fraction,ignitions\n";
  for (const auto& [key, seeds] : longest) {
    std::vector<double> per_swing, crossings, e;
    for (const auto& [seed, r] : seeds) {
      const double t_relax = r->record.scene.relaxation_periods * r->period_s, swings = (r->simulated_s - t_relax) / r->period_s;
      if (swings > 0.5) {
        per_swing.push_back(main_impacts_alternations(r->record.impacts, t_relax) / swings);
        crossings.push_back(main_impacts_crossings(r->record.impacts, t_relax) / swings);
      }
      for (double x : restitution_normal(r->record.impacts, t_relax)) e.push_back(x);
    }
    const Stat a = stat(per_swing), c = stat(crossings), b = stat(e);
    const auto& t = t_ig[key];
    o << key.first << ',' << fmt(key.second) << ',' << seeds.size() << ',' << cell(a.median) << ',' << cell(a.lo) << ','
      << cell(a.hi) << ',' << cell(c.median) << ',' << cell(b.median) << ',' << cell(b.lo) << ',' << cell(b.hi) << ',' << b.n << ','
      << cell(share_in_phase_window(t, half[key], -0.1, 0.3, kNaN)) << ',' << t.size() << '\n';
  }
  return o.str();
}

}  // namespace

namespace {

std::string interval(const Stat& s, const char* f) {
  if (s.n == 0) return "–";
  char b[96];
  std::snprintf(b, sizeof b, f, s.median, s.lo, s.hi);
  return b;
}

// ensemble.md: per reading and run, the medians with their 2.5-97.5 % intervals over the seeds.
std::string summary_md(const std::vector<EnsembleRow>& rows) {
  std::map<std::pair<std::string, std::string>, std::vector<const EnsembleRow*>> by;
  for (const auto& r : rows) by[{r.reading, r.run}].push_back(&r);
  std::ostringstream o;
  o << "# Ensemble\n\nMedian over the seeds [2.5 %, 97.5 % quantiles]; t(alpha_cum) over the seeds that reach it.\n\n"
       "| reading | run | nu [Hz] | k [1/s] | d_ig [m] | seeds | t(alpha_cum = 0.5) [s] | seeds reaching 0.5 | final alpha_cum | "
       "dying out (< 10 ignited) | first ignition [s] |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, v] : by) {
    std::vector<double> t05, fin, t1;
    int reach = 0, die = 0;
    for (const EnsembleRow* r : v) {
      t05.push_back(r->t05_s), fin.push_back(r->alpha_cum_final), t1.push_back(r->t_first_s);
      reach += std::isfinite(r->t05_s), die += dies_out(r->ignited);
    }
    const EnsembleRow& r0 = *v.front();
    char head[160];
    std::snprintf(head, sizeof head, "| %s | %s | %g | %g | %g | %zu | ", key.first.c_str(), key.second.c_str(), r0.nu_hz, r0.k_per_s,
                  r0.d_ig_m, v.size());
    o << head << interval(stat(t05), "%.3f [%.3f, %.3f]") << " | " << reach << " of " << v.size() << " | "
      << interval(stat(fin), "%.3f [%.3f, %.3f]") << " | " << die << " of " << v.size() << " | "
      << interval(stat(t1), "%.3f [%.3f, %.3f]") << " |\n";
  }
  return o.str();
}

}  // namespace

std::vector<ClaimRow> ensemble_claims(const std::vector<EnsembleRow>& rows) {
  std::vector<RunRecord> rec;
  rec.reserve(rows.size());
  for (const auto& r : rows) rec.push_back(r.record);
  return evaluate_claims(rec);
}

namespace {

// The typical seed of each reading (validation/claims.h typical_seed) and the rule that chose it.
std::string typical_seed_md(const std::vector<EnsembleRow>& rows) {
  std::vector<RunRecord> rec;
  std::set<std::string> readings;
  for (const auto& r : rows) rec.push_back(r.record), readings.insert(r.reading);
  std::ostringstream o;
  o << "\n## Typical seed\n\nThe seed whose t(alpha_cum = 0.5) lies nearest the medians over the seeds: over the Table 1 runs (not companions) whose "
       "median is reached, the smallest sum of |ln(t05(seed) / median)|; a seed that does not reach 0.5 in such a run is not typical.\n\n";
  for (const auto& rd : readings) {
    const int s = typical_seed(rec, rd);
    o << "- " << rd << " reading: " << (s > 0 ? "seed " + std::to_string(s) : std::string("none")) << '\n';
  }
  return o.str();
}

}  // namespace

namespace {

// The alpha_min claim's picture (docs/claims.md "α_min's effect, measured"), when the ensemble holds run 1's
// companion at alpha_min = 0.05: per seed, t(alpha_cum = 0.5) from the first ignition [s] of run 1 and its
// companion (the same trajectory: the pair is a paired comparison) beside the runs that carry nu's and
// d_ig's effects (runs 16, 2 and 4); one panel per reading; seeds that never reach 0.5 are left out.
void write_alpha_min_plot(const std::vector<EnsembleRow>& rows, const fs::path& out) {
  struct Run {
    const char* label;
    double nu, d_ig, alpha_min;
  };
  const Run runs[] = {{"run 1 (&#945;<sub>min</sub> = 0.3)", 14.6, 7e-4, 0.3},
                      {"run 1 at &#945;<sub>min</sub> = 0.05", 14.6, 7e-4, 0.05},
                      {"run 4 (d<sub>ig</sub> = 7&#215;10<sup>&#8722;5</sup> m)", 14.6, 7e-5, 0.3},
                      {"run 16 (11.6 Hz)", 11.6, 7e-4, 0.3},
                      {"run 2 (21.6 Hz)", 21.6, 7e-4, 0.3}};
  auto is = [](const EnsembleRow& r, const Run& x) { return has_table1_parameters(r.record.scene, x.nu, 684.5, x.d_ig, x.alpha_min); };
  if (std::none_of(rows.begin(), rows.end(), [&](const EnsembleRow& r) { return is(r, runs[1]); })) return;
  std::set<std::string> readings;
  for (const auto& r : rows) readings.insert(r.reading);
  Figure f;
  f.width_cm = kDoubleColumnCm, f.height_cm = 7, f.cols = static_cast<int>(readings.size());
  for (const auto& rd : readings) {
    Panel p;
    p.title = markup_escape(rd) + " reading", p.xlabel = "seed";
    p.ylabel = "t<sub>0.5</sub> &#8722; t<sub>first ignition</sub> [s]";
    int colour = 0;
    for (const Run& x : runs) {
      Series sr;
      sr.label = x.label, sr.style = Series::Points, sr.colour = colour++;
      for (const auto& r : rows)
        if (r.reading == rd && is(r, x) && std::isfinite(r.t05_s - r.t_first_s)) sr.x.push_back(r.seed), sr.y.push_back(r.t05_s - r.t_first_s);
      if (!sr.x.empty()) p.series.push_back(std::move(sr));
    }
    double hi = 0, last_seed = 1;  // [s], seeds: the axes from 0, room above the points for the legend
    for (const auto& sr : p.series)
      for (std::size_t k = 0; k < sr.y.size(); ++k) hi = std::max(hi, sr.y[k]), last_seed = std::max(last_seed, sr.x[k]);
    if (hi > 0) p.ymin = 0, p.ymax = hi * 1.7, p.xmin = 0.5, p.xmax = last_seed + 0.5;
    f.panels.push_back(std::move(p));
  }
  f.caption = "alpha_min's effect beside nu's and d_ig's: t(alpha_cum = 0.5) from the first ignition per seed; seeds that never reach 0.5 are not drawn.";
  fs::create_directories(out / "plots");
  write_figure(f, out / "plots" / "alpha_min_effect");
}

}  // namespace

void write_ensemble_outputs(const std::vector<EnsembleRow>& rows, const fs::path& out) {
  const std::vector<ClaimRow> claims = ensemble_claims(rows);
  write_file_atomic(out / "ensemble.md", summary_md(rows) + typical_seed_md(rows) +
                                             "\n## The paper's claims over the seeds\n\nFrom the members' run folders by the claims "
                                             "module (validation/claims.h; claims.json holds the same rows). Bold: the primary "
                                             "definition, its verdict the claim's.\n\n" + claims_markdown(claims));
  write_file_atomic(out / "claims.json", claims_json(claims));
  write_file_atomic(out / "ensemble_runs.csv", runs_csv(rows));
  write_file_atomic(out / "ensemble_summary.csv", summary_csv(rows));
  write_file_atomic(out / "ensemble_pooled.csv", pooled_csv(rows));
  write_alpha_min_plot(rows, out);
}

}  // namespace millviz
