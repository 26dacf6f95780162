#include "figures.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "gl_context.h"
#include "image.h"
#include "io.h"
#include "plot.h"
#include "initial_state.h"
#include "jmak.h"
#include "renderer.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

const RunData& need(const std::map<std::string, RunData>& runs, const std::string& n) {
  auto it = runs.find(n);
  if (it == runs.end()) throw std::runtime_error("figure needs run " + n);
  return it->second;
}

// "k = 684.5 s⁻¹" as markup (label_k) and as plain text for captions (caption_k).
std::string label_k(double k) { return "k = " + number_markup(k) + " s<sup>\u22121</sup>"; }
std::string caption_k(double k) { return "k = " + fmt_sig(k) + " s\u207b\u00b9"; }

Series curve(const std::string& label, const std::vector<double>& x, const std::vector<double>& y, int colour) {
  Series s;
  s.label = label;
  s.x = x;
  s.y = y;
  s.colour = colour;
  return s;
}

std::vector<double> inversion_points(double period, double t_max) {
  std::vector<double> v;
  for (int j = 0; j * 0.5 * period <= t_max; ++j) v.push_back(j * 0.5 * period);
  return v;
}

double horizon(const RunData& r) { return r.ac_t.empty() ? 0 : r.ac_t.back(); }


}  // namespace

// A figure being drawn: the plot, the CSV of exactly its data, and what make_figure returns.
struct FigureDraft {
  fs::path out;
  std::string stem;
  Figure figure;
  std::ostringstream csv;
  FigureOutput output;
};

namespace {

using Runs = std::map<std::string, RunData>;

// Figure 2: (a) initial and (b) relaxed configuration, rendered with the OSMesa renderer.
void draw_figure2(const Runs& runs, FigureDraft& d) {
  auto& o = d.output;
  auto& f = d.figure;
  auto& csv = d.csv;
  const fs::path& out = d.out;
  const std::string& stem = d.stem;
  const RunData& r = need(runs, "run01");
  const Scene& s = r.scene;
  // (a) the first snapshot, (b) the one nearest 0.2 s (reaction spreading in run01)
  const auto& ts = s.snapshot_times_s;
  if (ts.size() < 2) throw std::runtime_error("figure 2 needs two snapshot times in " + r.name);
  double tb = ts[1];
  for (double t : ts)
    if (std::abs(t - 0.2) < std::abs(tb - 0.2) && t > ts.front()) tb = t;
  const long s0 = std::lround(ts.front() / s.dt_s), s1 = std::lround(tb / s.dt_s);
  const SnapshotFile a = r.snapshot(s0), b = r.snapshot(s1);
  auto ctx = create_gl_context();
  RenderSettings rs;
  rs.width_px = 1560, rs.height_px = 720;  // 460 ppi in a panel of half the double column; room right of the vial for the bar
  rs.overlay_text_scale = 2.5;             // 15 px labels would print at 3 pt there; 2.5x: about 7 pt
  rs.overlay_time = false;                 // the panel's title gives the time
  Renderer ren(*ctx, rs);
  csv << "panel,t_s,particle_id,x_m,y_m,z_m,alpha\n";
  int k = 0;
  for (const SnapshotFile* sn : {&a, &b}) {
    FrameData fd;
    fd.centres = sn->xyz;
    fd.scalar = sn->alpha;
    fd.ball_centre = sn->ball;
    fd.particle_radius_m = static_cast<float>(s.particle_radius_m());
    fd.ball_radius_m = static_cast<float>(s.ball_radius_m());
    fd.vial_radius_m = static_cast<float>(s.vial_radius_m);
    fd.vial_length_m = static_cast<float>(s.vial_length_m);
    fd.t_s = sn->t_s;
    fd.period_s = s.period_s();
    const std::string img = stem + (k == 0 ? "a_render.png" : "b_render.png");
    write_png(out / img, Image{rs.width_px, rs.height_px, ren.render(fd)});
    o.files.push_back(img);
    Panel p;
    p.title = std::string(k == 0 ? "(a) initial ordered configuration, t = " : "(b) relaxed, reaction spreading, t = ") + number_markup(sn->t_s) + " s";
    p.image_png = (out / img).string();
    f.panels.push_back(p);
    for (std::size_t i = 0; i < sn->alpha.size(); ++i)
      csv << (k == 0 ? "a" : "b") << ',' << fmt(sn->t_s) << ',' << i << ',' << fmt(sn->xyz[3 * i]) << ','
          << fmt(sn->xyz[3 * i + 1]) << ',' << fmt(sn->xyz[3 * i + 2]) << ',' << fmt(sn->alpha[i]) << '\n';
    ++k;
  }
  f.cols = 2, f.width_cm = kDoubleColumnCm, f.height_cm = 4.5;
  o.caption = "Figure 2: (a) initial and (b) relaxed configurations of ball and powder, 14.6 Hz (run01, seed " +
              std::to_string(s.seed) + "); colour: conversion degree \u03b1 (blue low, red high), side view in the vial frame; scale bar in the vial's axial plane.";
}

// Figure 3: f(x) of the powder's x coordinate at three times of one swing.
void draw_figure3(const Runs& runs, FigureDraft& d) {
  auto& o = d.output;
  auto& f = d.figure;
  auto& csv = d.csv;
  const RunData& r = need(runs, "run01");
  if (r.hists.size() < 3) throw std::runtime_error("figure 3 needs three x histograms in run01");
  Panel p;
  p.xlabel = "x [m]";
  p.ylabel = "f(x) [m<sup>\u22121</sup>]";
  const char* names[] = {"after max. velocity", "max. velocity \u2192 inversion", "after inversion"};
  csv << "t_s,phase_t_over_T,x_center_m,f_per_m\n";
  for (int k = 0; k < 3; ++k) {
    const auto& h = r.hists[k];
    char lab[128];
    std::snprintf(lab, sizeof lab, "t = %.4f s, t/T = %.3f: %s", h.t_s, h.t_s / r.scene.period_s(), names[k]);
    Series s = curve(lab, h.x_m, h.f_per_m, k);
    s.style = Series::LinePoints;
    p.series.push_back(s);
    for (std::size_t b = 0; b < h.x_m.size(); ++b)
      csv << fmt(h.t_s) << ',' << fmt(h.t_s / r.scene.period_s()) << ',' << fmt(h.x_m[b]) << ',' << fmt(h.f_per_m[b]) << '\n';
  }
  p.xmin = -0.5 * r.scene.vial_length_m, p.xmax = 0.5 * r.scene.vial_length_m;
  f.panels.push_back(p);
  f.width_cm = kSingleColumnCm, f.height_cm = 7.5;
  o.caption = "Figure 3: distributions f(x) of the powder's x coordinate (bins " + fmt(r.scene.histogram_bin_m) +
              " m), three times of swing 3 at 14.6 Hz (run01). Vial bases at x = \u00b1" + fmt(0.5 * r.scene.vial_length_m) + " m.";
}

// Figure 4: (a) alpha(t) of three initial nearest neighbours (Eq. 2), (b) alpha_cum(t) (Eq. 3).
void draw_figure4(const Runs& runs, FigureDraft& d) {
  auto& o = d.output;
  auto& f = d.figure;
  auto& csv = d.csv;
  const RunData& r = need(runs, "run01");
  const Scene& s = r.scene;
  // three nearest neighbours in the initial lattice: the particle nearest the block centre and its two
  // nearest neighbours (the initial lattice as the engine starts from it)
  const InitialState init = initial_state(s);
  const auto &X = init.x, &Y = init.y, &Z = init.z;
  double cx = 0, cy = 0, cz = 0;
  for (int i = 0; i < s.particle_count; ++i) cx += X[i], cy += Y[i], cz += Z[i];
  cx /= s.particle_count, cy /= s.particle_count, cz /= s.particle_count;
  auto d2 = [&](int i, double x, double y, double z) {
    return (X[i] - x) * (X[i] - x) + (Y[i] - y) * (Y[i] - y) + (Z[i] - z) * (Z[i] - z);
  };
  int c = 0;
  for (int i = 1; i < s.particle_count; ++i)
    if (d2(i, cx, cy, cz) < d2(c, cx, cy, cz)) c = i;
  std::vector<int> ids(s.particle_count);
  for (int i = 0; i < s.particle_count; ++i) ids[i] = i;
  std::sort(ids.begin(), ids.end(), [&](int a, int b) { return d2(a, X[c], Y[c], Z[c]) < d2(b, X[c], Y[c], Z[c]); });
  Panel a, b;
  a.title = "(a)";
  a.xlabel = b.xlabel = "t [s]";
  a.ylabel = "\u03b1 [\u2013]";
  b.title = "(b)";
  b.ylabel = "\u03b1<sub>cum</sub> [\u2013]";
  csv << "panel,series,t_s,value\n";
  const double tmax = horizon(r);
  for (int k = 0; k < 3; ++k) {
    const int id = ids[k];
    std::vector<double> t, al;
    for (int q = 0; q <= 600; ++q) {
      const double tt = tmax * q / 600;
      t.push_back(tt);
      al.push_back(jmak_alpha(s.rate_constant_per_s, s.avrami_exponent, tt - r.t_ig[id]));  // Eq. (2)
      csv << "a,particle " << id << ',' << fmt(tt) << ',' << fmt(al.back()) << '\n';
    }
    char lab[96];
    if (std::isfinite(r.t_ig[id])) std::snprintf(lab, sizeof lab, "particle %d, t<sub>ig</sub> = %.5f s", id, r.t_ig[id]);
    else std::snprintf(lab, sizeof lab, "particle %d, never ignited", id);
    a.series.push_back(curve(lab, t, al, k));
  }
  if (dies_out(r.ignited)) {  // a degenerate panel says why
    const std::string why = "\nrun01 died out: " + std::to_string(r.ignited) + " ignited in this seed";
    a.title += why, b.title += why;
  }
  a.ymin = -0.02, a.ymax = 1.02;
  b.series.push_back(curve("\u03b1<sub>cum</sub>, run01", r.ac_t, r.ac, 0));
  b.legend_bottom_right = true;
  b.ymin = -0.02, b.ymax = 1.02;
  for (std::size_t q = 0; q < r.ac_t.size(); ++q) csv << "b,alpha_cum," << fmt(r.ac_t[q]) << ',' << fmt(r.ac[q]) << '\n';
  f.cols = 2, f.width_cm = kDoubleColumnCm, f.height_cm = 6.5;
  f.panels = {a, b};
  o.caption = "Figure 4: (a) \u03b1(t) of three particles that are nearest neighbours in the initial lattice, (b) \u03b1_cum(t); run01 (" +
              caption_k(s.rate_constant_per_s) + ", n = " + fmt(s.avrami_exponent) + ", seed " + std::to_string(s.seed) + ")." +
              (dies_out(r.ignited) ? " It died out in this seed: see --seeds N." : "") +
              (r.seed_note.empty() ? "" : " (" + r.seed_note + ")");
}

// Figure 5: cumulative distribution of ignition times and its derivative, with the inversion points.
void draw_figure5(const Runs& runs, FigureDraft& d) {
  auto& o = d.output;
  auto& f = d.figure;
  auto& csv = d.csv;
  const std::vector<std::pair<std::string, double>> sel = {{"run04", 3.5e-4}, {"run06", 7e-4}, {"run10", 1.4e-3}, {"run13", 1.4e-3}};
  csv << "run,panel,t_s,value\n";
  const char* letters[] = {"(a)", "(b)", "(c)", "(d)"};
  std::vector<Panel> up, down;
  int k = 0;
  for (const auto& [name, bin] : sel) {
    const RunData& r = need(runs, name);
    std::vector<double> t;
    for (double v : r.t_ig)
      if (std::isfinite(v)) t.push_back(v);
    std::sort(t.begin(), t.end());
    Panel u, d;
    u.title = std::string(letters[k]) + " " + name + ", " + label_k(r.scene.rate_constant_per_s);
    if (t.size() < 2) u.title += "\ndied out after the first ignition";
    if (!r.seed_note.empty()) u.title += "\n" + markup_escape(r.seed_note);
    u.xlabel = d.xlabel = "t [s]";
    u.ylabel = "F(t<sub>ig</sub>) [\u2013]";
    d.ylabel = "dF/dt [s<sup>\u22121</sup>]";
    const double t0 = t.empty() ? 0 : t.front(), t1 = t.empty() ? 1 : std::max(t.back(), t0 + bin);
    std::vector<double> cx, cy, hx, hy;
    for (std::size_t q = 0; q < t.size(); ++q) {
      cx.push_back(t[q]);
      cy.push_back(static_cast<double>(q + 1) / r.scene.particle_count);
    }
    const int nb = std::max(1, static_cast<int>(std::ceil((t1 - t0) / bin)));
    std::vector<long> cnt(nb, 0);
    for (double v : t) cnt[std::min(nb - 1, static_cast<int>((v - t0) / bin))]++;
    for (int q = 0; q < nb; ++q) {
      hx.push_back(t0 + (q + 0.5) * bin);
      hy.push_back(static_cast<double>(cnt[q]) / (r.scene.particle_count * bin));  // derivative of F [1/s]
    }
    Series sc = curve("", cx, cy, k);
    sc.style = Series::Step;
    Series sh = curve("bin " + fmt_sig(bin * 1e3, 3) + " ms", hx, hy, k);
    sh.style = Series::Step;
    u.series = {sc};
    d.series = {sh};
    u.vlines = d.vlines = inversion_points(r.scene.period_s(), t1);
    u.xmin = d.xmin = t0 - bin, u.xmax = d.xmax = t1 + bin;
    u.legend = d.legend = false;  // the bin in the lower panel's title: a legend of one entry would shorten its axes
    d.title = "bin " + fmt_sig(bin * 1e3, 3) + " ms";
    for (std::size_t q = 0; q < cx.size(); ++q) csv << name << ",cumulative," << fmt(cx[q]) << ',' << fmt(cy[q]) << '\n';
    for (std::size_t q = 0; q < hx.size(); ++q) csv << name << ",derivative," << fmt(hx[q]) << ',' << fmt(hy[q]) << '\n';
    up.push_back(u);
    down.push_back(d);
    ++k;
  }
  f.rows = 2, f.cols = 4, f.width_cm = kDoubleColumnCm, f.height_cm = 10;
  f.panels = up;
  f.panels.insert(f.panels.end(), down.begin(), down.end());
  o.caption = "Figure 5: cumulative distribution of ignition times F (upper) and dF/dt (lower, bins 0.35 to 1.4 ms), runs 4, 6, 10, 13; "
              "inversion points t = jT/2 as dashed lines, or as ticks along the upper axis where there are more than " +
              std::to_string(kMaxFullMarks) + ".";
}

// Figure 6: alpha_cum(t) against k, nu and d_ig.
void draw_figure6(const Runs& runs, FigureDraft& d) {
  auto& o = d.output;
  auto& f = d.figure;
  auto& csv = d.csv;
  const auto& groups = figure6_panels();
  csv << "panel,run,t_s,alpha_cum\n";
  const char* pl[] = {"a", "b", "c"};
  int g = 0;
  for (const auto& gr : groups) {
    Panel p;
    p.title = gr.title;
    p.xlabel = "t [s]";
    p.ylabel = "\u03b1<sub>cum</sub> [\u2013]";
    int c = 0;
    double tmax = 0;
    for (const auto& n : gr.runs) {
      const RunData& r = need(runs, n);
      std::string label = figure6_label(g, n, r.scene);
      if (dies_out(r.ignited)) label += "\ndied out: " + std::to_string(r.ignited) + " ignited";
      if (!r.seed_note.empty()) label += "\n" + markup_escape(r.seed_note);
      p.series.push_back(curve(label, r.ac_t, r.ac, c++));
      for (std::size_t q = 0; q < r.ac_t.size(); ++q) csv << pl[g] << ',' << n << ',' << fmt(r.ac_t[q]) << ',' << fmt(r.ac[q]) << '\n';
      if (g > 0) tmax = std::max(tmax, r.t05_s > 0 ? 2.5 * r.t05_s : horizon(r));
    }
    p.ymin = -0.02, p.ymax = 1.02;
    p.legend_bottom_right = true;
    if (g > 0 && tmax > 0) p.xmin = 0, p.xmax = tmax;
    f.panels.push_back(p);
    ++g;
  }
  f.cols = 3, f.width_cm = kDoubleColumnCm, f.height_cm = 6.5;
  o.caption = "Figure 6: \u03b1_cum(t) for different (a) k, (b) \u03bd, (c) d_ig (Table 1 runs; \u03b1_min = 0.3).";
}

}  // namespace

const std::vector<Figure6Panel>& figure6_panels() {
  static const std::vector<Figure6Panel> p = {
      {"(a) k (14.6 Hz, d<sub>ig</sub> = 7\u00d710<sup>\u22124</sup> m)", {"run01", "run05", "run09"}},
      {"(b) \u03bd (k = 684.5 s<sup>\u22121</sup>, d<sub>ig</sub> = 7\u00d710<sup>\u22124</sup> m)", {"run16", "run01", "run02"}},
      {"(c) d<sub>ig</sub> (14.6 Hz, k = 684.5 s<sup>\u22121</sup>)", {"run01", "run04"}}};
  return p;
}

std::string figure6_label(std::size_t g, const std::string& run, const Scene& s) {
  const std::string v = g == 0 ? label_k(s.rate_constant_per_s)
                        : g == 1 ? "\u03bd = " + number_markup(s.frequency_hz) + " Hz"
                                 : "d<sub>ig</sub> = " + number_markup(s.ignition_gap_m) + " m";
  return markup_escape(run) + ": " + v;
}

const std::vector<FigureRecipe>& figure_recipes() {
  static const std::vector<FigureRecipe> r = {
      {2, "initial and relaxed configurations, 14.6 Hz, coloured by conversion degree", {"run01"}, draw_figure2},
      {3, "distributions f(x) of the particles' x coordinate at three times of one swing, 14.6 Hz", {"run01"}, draw_figure3},
      {4, "alpha(t) of three initial nearest neighbours and alpha_cum(t), run 1", {"run01"}, draw_figure4},
      {5, "cumulative distributions of ignition times and their derivative, runs 4, 6, 10, 13", {"run04", "run06", "run10", "run13"}, draw_figure5},
      {6, "alpha_cum(t) for different k, nu and d_ig", {"run01", "run05", "run09", "run16", "run02", "run04"}, draw_figure6},
  };
  return r;
}

FigureOutput make_figure(int number, const std::map<std::string, RunData>& runs, const fs::path& out) {
  const auto& recipes = figure_recipes();
  const auto it = std::find_if(recipes.begin(), recipes.end(), [&](const FigureRecipe& r) { return r.number == number; });
  if (it == recipes.end())
    throw std::runtime_error("figure " + std::to_string(number) + " does not exist; accepted: 2, 3, 4, 5, 6");
  FigureDraft d;
  d.out = out;
  d.stem = "fig" + std::to_string(number);
  d.output.number = number;
  it->draw(runs, d);
  d.figure.caption = d.output.caption;
  write_figure(d.figure, out / d.stem);
  write_file_atomic(out / (d.stem + ".csv"), d.csv.str());
  d.output.files.insert(d.output.files.begin(), {d.stem + ".png", d.stem + ".svg", d.stem + ".pdf", d.stem + ".csv"});
  return d.output;
}

}  // namespace millviz
