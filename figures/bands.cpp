// Figures 3, 4(b), 5 and 6 over seeds (docs/figures.md, "Ensembles"): the median over the seeds and a
// band from the 5 % to the 95 % quantile (linear between order statistics), each on a common grid.
// alpha_cum(t) is recomputed from each seed's ignition times (Eq. 3), so the seeds share one time grid;
// past a run's end it continues in closed form when the run had stopped spreading (extinct or complete)
// and is left out when the run stopped at its horizon while still spreading.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "constants.h"
#include "figures.h"
#include "io.h"
#include "jmak.h"
#include "plot.h"
#include "stats.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

using Seeds = std::vector<RunData>;

double q(const std::vector<double>& v, double p) { return quantile(v, p); }

// alpha_cum(t) of one seed (Eq. 3 from its ignition times); NaN past its end while it was still spreading.
double alpha_cum_at(const RunData& r, double t) {
  if (r.grows_past_end && !r.ac_t.empty() && t > r.ac_t.back() + 1e-12) return kNaN;
  double sum = 0;
  for (double ti : r.t_ig)
    if (std::isfinite(ti)) sum += jmak_alpha(r.scene.rate_constant_per_s, r.scene.avrami_exponent, t - ti);  // Eq. (2)
  return sum / r.scene.particle_count;
}

int died_out(const Seeds& s) {
  int m = 0;
  for (const auto& r : s) m += dies_out(r.ignited);
  return m;
}

// The median line and the 5-95 % band of per-seed values y[seed][k] on grid x.
Series band(const std::string& label, const std::vector<double>& x, const std::vector<std::vector<double>>& y, int colour,
            std::ostream& csv, const std::string& prefix) {
  Series s;
  s.label = label, s.x = x, s.colour = colour;
  for (std::size_t k = 0; k < x.size(); ++k) {
    std::vector<double> v;
    for (const auto& ys : y) v.push_back(ys[k]);
    s.y.push_back(q(v, 0.5)), s.y_lo.push_back(q(v, 0.05)), s.y_hi.push_back(q(v, 0.95));
    int n = 0;
    for (double a : v) n += std::isfinite(a);
    csv << prefix << ',' << fmt(x[k]) << ',' << (std::isfinite(s.y[k]) ? fmt(s.y[k]) : "") << ','
        << (std::isfinite(s.y_lo[k]) ? fmt(s.y_lo[k]) : "") << ',' << (std::isfinite(s.y_hi[k]) ? fmt(s.y_hi[k]) : "") << ','
        << n << '\n';
  }
  return s;
}

const Seeds& need(const std::map<std::string, Seeds>& runs, const std::string& n) {
  auto it = runs.find(n);
  if (it == runs.end() || it->second.empty()) throw std::runtime_error("figure needs the seeds of run " + n);
  return it->second;
}

// "dies out in m of N seeds" on a second line of a title or legend entry.
std::string seeds_note(const Seeds& s) {
  const int m = died_out(s);
  const std::string n = "dies out in " + std::to_string(m) + " of " + std::to_string(s.size()) + " seeds";
  return m == 0 ? "" : "\n" + n;  // a title's or a legend entry's second line
}

std::vector<double> grid(double t1, int n) {
  std::vector<double> x;
  for (int k = 0; k <= n; ++k) x.push_back(t1 * k / n);
  return x;
}

double last_time(const Seeds& s) {
  double t = 0;
  for (const auto& r : s) t = std::max(t, r.ac_t.empty() ? 0.0 : r.ac_t.back());
  return t;
}

Series alpha_cum_band(const Seeds& s, const std::vector<double>& x, const std::string& label, int colour, std::ostream& csv,
                      const std::string& prefix) {
  std::vector<std::vector<double>> y;
  for (const auto& r : s) {
    std::vector<double> v;
    for (double t : x) v.push_back(alpha_cum_at(r, t));
    y.push_back(v);
  }
  return band(label, x, y, colour, csv, prefix);
}

void figure3(const std::map<std::string, Seeds>& runs, Figure& f, std::ostream& csv, std::string& caption) {
  const Seeds& s = need(runs, "run01");
  Panel p;
  p.xlabel = "x [m]", p.ylabel = "f(x) [m<sup>\u22121</sup>]";
  csv << "panel,series,x_m,median,q05,q95,seeds\n";
  for (std::size_t k = 0; k < 3 && k < s.front().hists.size(); ++k) {
    std::vector<std::vector<double>> y;
    for (const auto& r : s)
      if (r.hists.size() > k) y.push_back(r.hists[k].f_per_m);
    const auto& h = s.front().hists[k];
    char lab[96];
    std::snprintf(lab, sizeof lab, "t = %.4f s, t/T = %.3f", h.t_s, h.t_s / s.front().scene.period_s());
    p.series.push_back(band(lab, h.x_m, y, static_cast<int>(k), csv, "a,t=" + fmt(h.t_s)));
  }
  p.xmin = -0.5 * s.front().scene.vial_length_m, p.xmax = 0.5 * s.front().scene.vial_length_m;
  f.panels = {p};
  f.width_cm = kSingleColumnCm, f.height_cm = 7;
  caption = "Figure 3 over " + std::to_string(s.size()) + " seeds: f(x) of the powder's x coordinate at three times of swing 3 "
            "(run01); line: median, band: 5\u201395 % of the seeds.";
}

void figure4b(const std::map<std::string, Seeds>& runs, Figure& f, std::ostream& csv, std::string& caption) {
  const Seeds& s = need(runs, "run01");
  Panel p;
  p.title = "(b) \u03b1<sub>cum</sub>, run01" + seeds_note(s);
  p.xlabel = "t [s]", p.ylabel = "\u03b1<sub>cum</sub> [\u2013]";
  csv << "panel,series,t_s,median,q05,q95,seeds\n";
  p.series.push_back(alpha_cum_band(s, grid(last_time(s), 600), "median of " + std::to_string(s.size()) + " seeds", 0, csv, "b,alpha_cum"));
  p.ymin = -0.02, p.ymax = 1.02, p.legend_bottom_right = true;
  f.panels = {p};
  f.width_cm = kSingleColumnCm, f.height_cm = 6.5;
  caption = "Figure 4(b) over " + std::to_string(s.size()) + " seeds: \u03b1_cum(t) of run01; line: median, band: 5\u201395 % of the seeds.";
}

void figure5(const std::map<std::string, Seeds>& runs, Figure& f, std::ostream& csv, std::string& caption) {
  const std::vector<std::pair<std::string, double>> sel = {{"run04", 3.5e-4}, {"run06", 7e-4}, {"run10", 1.4e-3}, {"run13", 1.4e-3}};
  const char* letters[] = {"(a)", "(b)", "(c)", "(d)"};
  csv << "panel,series,t_s,median,q05,q95,seeds\n";
  std::vector<Panel> up, down;
  int k = 0;
  for (const auto& [name, bin] : sel) {
    const Seeds& s = need(runs, name);
    double t0 = std::numeric_limits<double>::infinity(), t1 = 0;
    for (const auto& r : s)
      for (double t : r.t_ig)
        if (std::isfinite(t)) t0 = std::min(t0, t), t1 = std::max(t1, t);
    if (!std::isfinite(t0)) t0 = 0, t1 = 1;
    t1 = std::max(t1, t0 + bin);
    const int nb = std::max(1, static_cast<int>(std::ceil((t1 - t0) / bin)));
    std::vector<double> xc, xh;
    for (int b = 0; b <= nb; ++b) xc.push_back(t0 + b * bin);
    for (int b = 0; b < nb; ++b) xh.push_back(t0 + (b + 0.5) * bin);
    std::vector<std::vector<double>> F, D;
    for (const auto& r : s) {
      std::vector<double> fc(xc.size(), 0), dh(nb, 0);
      for (double t : r.t_ig) {
        if (!std::isfinite(t)) continue;
        for (std::size_t b = 0; b < xc.size(); ++b) fc[b] += t <= xc[b];
        dh[std::min(nb - 1, static_cast<int>((t - t0) / bin))] += 1;
      }
      for (auto& v : fc) v /= r.scene.particle_count;
      for (auto& v : dh) v /= r.scene.particle_count * bin;  // derivative of F [1/s]
      F.push_back(fc), D.push_back(dh);
    }
    Panel u, d;
    u.title = std::string(letters[k]) + " " + name + seeds_note(s);
    u.xlabel = d.xlabel = "t [s]", u.ylabel = "F(t<sub>ig</sub>) [\u2013]", d.ylabel = "dF/dt [s<sup>\u22121</sup>]";
    u.series = {band("", xc, F, k, csv, name + ",cumulative")};
    d.series = {band("bin " + fmt_sig(bin * 1e3, 3) + " ms", xh, D, k, csv, name + ",derivative")};
    d.series[0].style = Series::Step;
    for (double v = 0; v <= t1; v += 0.5 * s.front().scene.period_s()) u.vlines.push_back(v);
    d.vlines = u.vlines;
    u.xmin = d.xmin = t0 - bin, u.xmax = d.xmax = t1 + bin;
    u.legend = d.legend = false;  // the bin in the lower panel's title: a legend of one entry would shorten its axes
    d.title = "bin " + fmt_sig(bin * 1e3, 3) + " ms";
    up.push_back(u), down.push_back(d);
    ++k;
  }
  f.rows = 2, f.cols = 4, f.width_cm = kDoubleColumnCm, f.height_cm = 10;
  f.panels = up;
  f.panels.insert(f.panels.end(), down.begin(), down.end());
  caption = "Figure 5 over " + std::to_string(need(runs, "run04").size()) + " seeds: F(t_ig) (upper) and dF/dt (lower) of runs 4, 6, 10, 13; "
            "line: median, band: 5\u201395 % of the seeds; inversion points t = jT/2 as dashed lines, or as ticks along the upper axis "
            "where there are more than " + std::to_string(kMaxFullMarks) + ".";
}

void figure6(const std::map<std::string, Seeds>& runs, Figure& f, std::ostream& csv, std::string& caption) {
  const auto& groups = figure6_panels();
  csv << "panel,series,t_s,median,q05,q95,seeds\n";
  const char* pl[] = {"a", "b", "c"};
  for (std::size_t g = 0; g < groups.size(); ++g) {
    Panel p;
    p.title = groups[g].title;
    p.xlabel = "t [s]", p.ylabel = "\u03b1<sub>cum</sub> [\u2013]";
    double tmax = 0;
    for (const auto& n : groups[g].runs) tmax = std::max(tmax, last_time(need(runs, n)));
    if (g > 0) tmax = std::min(tmax, 0.5);
    int c = 0;
    for (const auto& n : groups[g].runs) {
      const Seeds& s = need(runs, n);
      const std::string lab = figure6_label(g, n, s.front().scene) + seeds_note(s);
      p.series.push_back(alpha_cum_band(s, grid(tmax, 600), lab, c++, csv, std::string(pl[g]) + "," + n));
    }
    p.ymin = -0.02, p.ymax = 1.02, p.legend_bottom_right = true;
    f.panels.push_back(p);
  }
  f.cols = 3, f.width_cm = kDoubleColumnCm, f.height_cm = 6.5;
  caption = "Figure 6 over " + std::to_string(need(runs, "run01").size()) + " seeds: \u03b1_cum(t) for different (a) k, (b) \u03bd, "
            "(c) d_ig; line: median, band: 5\u201395 % of the seeds.";
}

}  // namespace

FigureOutput make_band_figure(int number, const std::map<std::string, std::vector<RunData>>& runs, const fs::path& out) {
  Figure f;
  std::ostringstream csv;
  std::string caption;
  std::string stem = "fig" + std::to_string(number);
  if (number == 3) figure3(runs, f, csv, caption);
  else if (number == 4) figure4b(runs, f, csv, caption), stem = "fig4b";
  else if (number == 5) figure5(runs, f, csv, caption);
  else if (number == 6) figure6(runs, f, csv, caption);
  else throw std::runtime_error("figure " + std::to_string(number) + " has no seed bands; accepted: 3, 4, 5, 6");
  f.caption = caption;
  write_figure(f, out / (stem + "_seeds"));
  write_file_atomic(out / (stem + "_seeds.csv"), csv.str());
  FigureOutput o;
  o.number = number;
  o.caption = caption;
  o.files = {stem + "_seeds.png", stem + "_seeds.svg", stem + "_seeds.pdf", stem + "_seeds.csv"};
  return o;
}

}  // namespace millviz
