// The ensemble's statistics (README "Ensembles"): per seed, per run over the seeds, and pooled per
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

#include "ensemble.h"
#include "io.h"
#include "jmak.h"
#include "run_folder.h"
#include "figures.h"
#include "stats.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


double opt(const nlohmann::json& j, const char* key) { return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN; }
std::string cell(double v) { return std::isfinite(v) ? fmt(v) : std::string(); }

struct Stat {
  double median = kNaN, lo = kNaN, hi = kNaN;
  int n = 0;
};
Stat stat(const std::vector<double>& all) {
  std::vector<double> v;
  for (double x : all)
    if (std::isfinite(x)) v.push_back(x);
  return {quantile(v, 0.5), quantile(v, 0.025), quantile(v, 0.975), static_cast<int>(v.size())};
}

}  // namespace


EnsembleRow read_member(const Scene& s, const std::string& run, const std::string& reading, int seed, const fs::path& dir) {
  EnsembleRow r;
  r.run = run, r.reading = reading, r.seed = seed;
  r.t01_s = r.t05_s = r.t09_s = r.t_first_s = kNaN;
  const auto m = nlohmann::json::parse(read_file(dir / run_files::kManifest));
  r.end_reason = m.value("end_reason", "");
  r.simulated_s = m.value("simulated_time_s", 0.0);
  r.nu_hz = s.frequency_hz, r.k_per_s = s.rate_constant_per_s, r.d_ig_m = s.ignition_gap_m, r.alpha_min = s.alpha_min;
  r.avrami_n = s.avrami_exponent;
  r.period_s = s.period_s();
  r.dir = dir, r.dt_s = s.dt_s, r.lattice_spacing_m = s.lattice_spacing_m, r.vial_length_m = s.vial_length_m;
  r.snapshot_times_s = s.snapshot_times_s, r.histogram_times_s = s.histogram_times_s;
  if (m.contains("reaction")) {
    const auto& rj = m["reaction"];
    r.t01_s = opt(rj, "t_alpha_cum_0.1_s"), r.t05_s = opt(rj, "t_alpha_cum_0.5_s"), r.t09_s = opt(rj, "t_alpha_cum_0.9_s");
    r.alpha_cum_final = rj.value("alpha_cum_final", 0.0);
    r.ignited = rj.value("ignited", 0);
    if (rj.contains("ignition") && rj["ignition"].value("particle", -1) >= 0) {
      r.t_first_s = rj["ignition"].value("t_s", kNaN);
      r.first_candidates = rj["ignition"].value("candidates", 0);
    }
  }
  if (fs::exists(dir / run_files::kIgnition))
    for (const auto& row : read_csv_rows(dir / run_files::kIgnition)) r.t_ig_s.push_back(std::stod(row[1]));
  for (const auto& row : fs::exists(dir / run_files::kImpacts) ? read_csv_rows(dir / run_files::kImpacts) : std::vector<std::vector<std::string>>{}) {
    const double t = std::stod(row[0]), v = std::stod(row[3]), ke0 = std::stod(row[4]), ke1 = std::stod(row[5]);
    if (row[2] == "lateral" || t < 2 * r.period_s || v < 0.5) continue;  // main ball-base impacts after two swings
    r.main_impacts.push_back({t, v, ke0 > 0 ? std::sqrt(std::max(0.0, ke1 / ke0)) : kNaN});
  }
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

// Per reading and frequency, pooled over seeds: main impacts per swing and the ball's restitution from
// the longest run of each trajectory; ignitions (after the first) within +-10 % of a half swing of an
// inversion point, over every run (uniform timing gives 20 %).
std::string pooled_csv(const std::vector<EnsembleRow>& rows) {
  std::map<std::pair<std::string, double>, std::map<int, const EnsembleRow*>> longest;
  std::map<std::pair<std::string, double>, std::pair<long, long>> phase;  // near, all
  for (const auto& r : rows) {
    const EnsembleRow*& l = longest[{r.reading, r.nu_hz}][r.seed];
    if (!l || r.simulated_s > l->simulated_s) l = &r;
    const double half = 0.5 * r.period_s;
    auto& [near, all] = phase[{r.reading, r.nu_hz}];
    for (double t : r.t_ig_s) {
      if (t == r.t_first_s) continue;
      const double ph = t / half - std::floor(t / half);
      ++all;
      near += ph < 0.1 || ph > 0.9;
    }
  }
  std::ostringstream o;
  o << "reading,nu_hz,seeds,main_impacts_per_swing_median,main_impacts_per_swing_q2.5,main_impacts_per_swing_q97.5,"
       "restitution_median,restitution_q2.5,restitution_q97.5,main_impacts,ignitions_near_inversion_fraction,ignitions\n";
  for (const auto& [key, seeds] : longest) {
    std::vector<double> per_swing, e;
    for (const auto& [seed, r] : seeds) {
      const double swings = (r->simulated_s - 2 * r->period_s) / r->period_s;
      if (swings > 0.5) per_swing.push_back(r->main_impacts.size() / swings);
      for (const auto& im : r->main_impacts) e.push_back(im.restitution);
    }
    const Stat a = stat(per_swing), b = stat(e);
    const auto [near, all] = phase[key];
    o << key.first << ',' << fmt(key.second) << ',' << seeds.size() << ',' << cell(a.median) << ',' << cell(a.lo) << ','
      << cell(a.hi) << ',' << cell(b.median) << ',' << cell(b.lo) << ',' << cell(b.hi) << ',' << b.n << ','
      << cell(all ? static_cast<double>(near) / all : kNaN) << ',' << all << '\n';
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

namespace {

// The paper's claims over the seeds, one column per reading, each with the rule that gives its verdict.
struct ClaimRow {
  std::string claim, paper, rule;
  std::map<std::string, std::string> by_reading;  // measured; verdict
};

std::vector<double> values(const std::vector<EnsembleRow>& rows, const std::string& reading, const std::string& run,
                           double EnsembleRow::*f) {
  std::vector<double> v;
  for (const auto& r : rows)
    if (r.reading == reading && r.run == run) v.push_back(r.*f);
  return v;
}

// Relaxation, compactness and Figure 3 over the seeds, from the longest run of each 14.6 Hz trajectory
// (its snapshots and compactness.csv); rows 7-10 of the claims.
void mechanics_claims(const std::map<int, const EnsembleRow*>& longest, std::vector<ClaimRow>& c, const std::string& rd) {
  std::vector<double> kept, near, extent;
  int fig3 = 0, fig3_seeds = 0;
  double relax_t = kNaN, half_length = kNaN;
  std::vector<double> e3[3];
  for (const auto& [seed, r] : longest) {
    half_length = 0.5 * r->vial_length_m;
    // relaxation: the last snapshot within two swings
    double t_rel = -1;
    for (double t : r->snapshot_times_s)
      if (t > 0 && t <= 2 * r->period_s + 1e-12) t_rel = std::max(t_rel, t);
    const fs::path s0 = r->dir / run_files::snapshot(0), s1 = r->dir / run_files::snapshot(std::lround(t_rel / r->dt_s));
    if (t_rel > 0 && fs::exists(s0) && fs::exists(s1)) {
      kept.push_back(neighbour_pairs_kept(read_vtk_snapshot(s0), {read_vtk_snapshot(s1)}, r->lattice_spacing_m).at(0));
      relax_t = t_rel;
    }
    // compactness over time after relaxation, and at the Figure 3 times
    const fs::path cf = r->dir / run_files::kCompactness;
    if (!fs::exists(cf)) continue;
    std::vector<double> nw, ex;
    std::vector<std::pair<double, double>> series;  // t, x-extent
    for (const auto& row : read_csv_rows(cf)) {
      const double t = std::stod(row.at(0)), f = std::stod(row.at(1)), e = std::stod(row.at(2));
      series.emplace_back(t, e);
      if (t >= 2 * r->period_s) nw.push_back(f), ex.push_back(e);
    }
    near.push_back(quantile(nw, 0.5)), extent.push_back(quantile(ex, 0.5));
    if (r->histogram_times_s.size() == 3 && !series.empty()) {
      double e[3];
      for (int k = 0; k < 3; ++k) {  // the row nearest each Figure 3 time
        const double t = r->histogram_times_s[k];
        auto it = std::min_element(series.begin(), series.end(), [t](const auto& a, const auto& b) { return std::abs(a.first - t) < std::abs(b.first - t); });
        e[k] = it->second;
        e3[k].push_back(e[k]);
      }
      ++fig3_seeds;
      fig3 += e[1] > e[0] && e[1] > e[2];
    }
  }
  char b[320];
  const Stat k = stat(kept), nwf = stat(near), ext = stat(extent);
  std::snprintf(b, sizeof b, "%.1f %% [%.1f, %.1f] of the initial pairs kept at t = %g s, %d seeds; %s", 100 * k.median, 100 * k.lo,
                100 * k.hi, relax_t, k.n, k.hi < 0.2 ? "agrees" : "differs");
  c[7].by_reading[rd] = k.n ? b : "no snapshot within two swings; not shown";
  const std::string none = "no compactness.csv in these runs (written since trajectory format 02); not shown";
  std::snprintf(b, sizeof b, "%.2f [%.2f, %.2f] within one diameter of a wall, %d seeds; %s", nwf.median, nwf.lo, nwf.hi, nwf.n,
                nwf.lo > 0.75 ? "agrees" : "differs");
  c[8].by_reading[rd] = nwf.n ? b : none;
  std::snprintf(b, sizeof b, "%.1f mm [%.1f, %.1f] (half the vial: %.1f mm), %d seeds; %s", 1e3 * ext.median, 1e3 * ext.lo, 1e3 * ext.hi,
                1e3 * half_length, ext.n, ext.hi < half_length ? "agrees" : "differs");
  c[9].by_reading[rd] = ext.n ? b : none;
  std::snprintf(b, sizeof b, "x-extent %.1f, %.1f, %.1f mm (medians at the three times); expanded then contracting in %d of %d seeds; %s",
                1e3 * quantile(e3[0], 0.5), 1e3 * quantile(e3[1], 0.5), 1e3 * quantile(e3[2], 0.5), fig3, fig3_seeds,
                2 * fig3 >= fig3_seeds ? "agrees" : "differs");
  c[10].by_reading[rd] = fig3_seeds ? b : none;
}

std::string claims_md(const std::vector<EnsembleRow>& rows) {
  std::set<std::string> readings;
  for (const auto& r : rows) readings.insert(r.reading);
  std::vector<ClaimRow> c(12);
  c[0] = {"ball impacts with the bases (14.6 Hz)", "about two main impacts per swing", "agrees when 2 lies in the 2.5-97.5 % interval over seeds", {}};
  c[1] = {"effective restitution of the ball (14.6 Hz)", "about 0.5", "agrees when 0.5 lies in the 2.5-97.5 % interval over all main impacts", {}};
  c[2] = {"ignitions at or near the inversion points (14.6 Hz, all runs)", "a significant number", "agrees when the share within +-10 % of a half swing of an inversion exceeds 1.2 x the 20 % of uniform timing", {}};
  c[3] = {"propagation against k (runs 1, 5, 9)", "accelerates strongly as k increases", "agrees when the medians of t(alpha_cum = 0.5) fall with k and their intervals do not overlap", {}};
  c[4] = {"propagation against nu (runs 16, 1, 2)", "accelerates only slightly as nu increases", "slight when the medians of t(alpha_cum = 0.5) at 11.6 and 21.6 Hz differ by less than 25 %", {}};
  c[5] = {"run 4 spreads (Figure 5(a))", "it spreads", "agrees when at least half the seeds reach alpha_cum = 0.5", {}};
  c[6] = {"propagation against d_ig (runs 4, 1 at 14.6 Hz; 3, 2 at 21.6 Hz)", "accelerates only slightly as d_ig increases",
          "slight when the medians of t(alpha_cum = 0.5) at d_ig = 7e-5 and 7e-4 m differ by less than 25 % at both frequencies", {}};
  c[7] = {"relaxation (14.6 Hz)", "information about the starting conditions lost within two swings",
          "agrees when, at the last snapshot within two swings, the 97.5 % quantile over seeds of the share of initial "
          "nearest-neighbour pairs (<= 1.05 lattice spacings) still that close is below 20 %", {}};
  c[8] = {"particles at the walls (14.6 Hz)", "the vast majority remain in contact with the reactor walls or quite close to them",
          "agrees when the 2.5 % quantile over seeds of the median over time (t >= 2 swings) of the fraction of particles "
          "within one diameter of a wall exceeds 0.75", {}};
  c[9] = {"compact granular body (14.6 Hz)", "remains quite compact, never spreading across the reactor",
          "agrees when the 97.5 % quantile over seeds of the median over time (t >= 2 swings) of the x-extent holding "
          "the central 90 % of the particles is below half the vial length", {}};
  c[10] = {"Figure 3: expansion, then contraction (14.6 Hz)", "broad at the intermediate time (expanded), contracting after the inversion",
           "agrees when in at least half the seeds the x-extent holding the central 90 % at the intermediate time of Figure 3 "
           "exceeds the extents at the first and the last time", {}};
  c[11] = {"single-particle reaction time", "complete in about 6e-2 s at k = 684.5 1/s",
           "by construction: follows from Eq. 2, not a measurement", {}};
  char b[320];
  for (const auto& rd : readings) {
    std::vector<double> per_swing, e;
    long near = 0, all = 0;
    std::map<int, const EnsembleRow*> longest;
    for (const auto& r : rows) {
      if (r.reading != rd || r.nu_hz != 14.6) continue;
      const EnsembleRow*& l = longest[r.seed];
      if (!l || r.simulated_s > l->simulated_s) l = &r;
      for (double t : r.t_ig_s) {
        if (t == r.t_first_s) continue;
        const double ph = t / (0.5 * r.period_s) - std::floor(t / (0.5 * r.period_s));
        ++all, near += ph < 0.1 || ph > 0.9;
      }
    }
    for (const auto& [seed, r] : longest) {
      per_swing.push_back(r->main_impacts.size() / std::max(1e-9, (r->simulated_s - 2 * r->period_s) / r->period_s));
      for (const auto& im : r->main_impacts) e.push_back(im.restitution);
    }
    const Stat a = stat(per_swing), re = stat(e);
    std::snprintf(b, sizeof b, "%.2f [%.2f, %.2f] per swing, %d seeds; %s", a.median, a.lo, a.hi, a.n, a.n && a.lo <= 2 && 2 <= a.hi ? "agrees" : "differs");
    c[0].by_reading[rd] = b;
    std::snprintf(b, sizeof b, "%.2f [%.2f, %.2f] over %d impacts; %s", re.median, re.lo, re.hi, re.n, re.n && re.lo <= 0.5 && 0.5 <= re.hi ? "agrees" : "differs");
    c[1].by_reading[rd] = b;
    const double share = all ? static_cast<double>(near) / all : 0;
    std::snprintf(b, sizeof b, "%.1f %% of %ld ignitions; %s", 100 * share, all, share > 0.24 ? "agrees" : "differs");
    c[2].by_reading[rd] = b;
    auto t05 = [&](const char* run) { return stat(values(rows, rd, run, &EnsembleRow::t05_s)); };
    const Stat k1 = t05("run01"), k2 = t05("run05"), k3 = t05("run09");
    std::snprintf(b, sizeof b, "%.3f, %.3f, %.3f s (k = 684.5, 68.45, 6.845 1/s); %s", k1.median, k2.median, k3.median,
                  k1.n && k2.n && k3.n && k1.hi < k2.lo && k2.hi < k3.lo ? "agrees" : "not shown");
    c[3].by_reading[rd] = b;
    const Stat n1 = t05("run16"), n2 = t05("run01"), n3 = t05("run02");
    const double rel = n1.n && n3.n ? std::abs(n1.median - n3.median) / n1.median : kNaN;
    std::snprintf(b, sizeof b, "%.3f, %.3f, %.3f s (11.6, 14.6, 21.6 Hz), %.0f %% apart; %s", n1.median, n2.median, n3.median, 100 * rel,
                  std::isfinite(rel) ? (rel < 0.25 ? "agrees" : "stronger than slightly") : "not shown");
    c[4].by_reading[rd] = b;
    const auto r4 = values(rows, rd, "run04", &EnsembleRow::t05_s);
    int reach = 0;
    for (double t : r4) reach += std::isfinite(t);
    std::snprintf(b, sizeof b, "reaches alpha_cum = 0.5 in %d of %zu seeds; %s", reach, r4.size(), !r4.empty() && 2 * reach >= static_cast<int>(r4.size()) ? "agrees" : "differs");
    c[5].by_reading[rd] = b;
    const Stat d4 = t05("run04"), d1 = t05("run01"), d3 = t05("run03"), d2 = t05("run02");
    const double r14 = d4.n && d1.n ? std::abs(d4.median - d1.median) / d4.median : kNaN;
    const double r21 = d3.n && d2.n ? std::abs(d3.median - d2.median) / d3.median : kNaN;
    std::snprintf(b, sizeof b, "14.6 Hz: %.3f, %.3f s (%.0f %% apart); 21.6 Hz: %.3f, %.3f s (%.0f %% apart); %s", d4.median, d1.median,
                  100 * r14, d3.median, d2.median, 100 * r21,
                  std::isfinite(r14) && std::isfinite(r21) ? (r14 < 0.25 && r21 < 0.25 ? "agrees" : "stronger than slightly") : "not shown");
    c[6].by_reading[rd] = b;
    mechanics_claims(longest, c, rd);
    // Eq. (2) inverted at alpha = 0.99 for run 1's k and n: what "complete in about 6e-2 s" follows from
    c[11].by_reading[rd] = "not shown (no run01 in the ensemble)";
    for (const auto& r : rows)
      if (r.reading == rd && r.run == "run01") {
        std::snprintf(b, sizeof b, "alpha = 0.99 at %.3f s after ignition (k = %g 1/s, n = %g); by construction",
                      jmak_time(r.k_per_s, r.avrami_n, 0.99), r.k_per_s, r.avrami_n);
        c[11].by_reading[rd] = b;
        break;
      }
  }
  std::ostringstream o;
  o << "\n## The paper's claims over the seeds\n\nComputed from the ensemble's runs (ensemble_runs.csv); each verdict follows "
       "the rule in its row.\n\n| claim | paper | rule |";
  for (const auto& rd : readings) o << ' ' << rd << " reading |";
  o << "\n|---|---|---|";
  for (std::size_t k = 0; k < readings.size(); ++k) o << "---|";
  o << '\n';
  for (const auto& r : c) {
    o << "| " << r.claim << " | " << r.paper << " | " << r.rule << " |";
    for (const auto& rd : readings) o << ' ' << r.by_reading.at(rd) << " |";
    o << '\n';
  }
  return o.str();
}

}  // namespace

std::string ensemble_claims_md(const std::vector<EnsembleRow>& rows) { return claims_md(rows); }

void write_ensemble_outputs(const std::vector<EnsembleRow>& rows, const fs::path& out) {
  write_file_atomic(out / "ensemble.md", summary_md(rows) + claims_md(rows));
  write_file_atomic(out / "ensemble_runs.csv", runs_csv(rows));
  write_file_atomic(out / "ensemble_summary.csv", summary_csv(rows));
  write_file_atomic(out / "ensemble_pooled.csv", pooled_csv(rows));
}

}  // namespace millviz
