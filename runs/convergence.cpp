// `millviz convergence` (docs/accuracy.md): error against wall time over a range of time
// steps for each wall scheme, against a reference, for one scene. All runs branch from one relaxed state.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "io.h"
#include "observers.h"
#include "plot.h"
#include "reaction.h"
#include "replay.h"
#include "run.h"
#include "simulation.h"
#include "step_loop.h"
#include "studies.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

using StudyClock = std::chrono::steady_clock;

struct Sample {
  std::string scheme;
  double dt = 0;
  std::string status = "ok";
  double wall_s = 0;
  Vec3 ball;            // [m] at t0 + h_short
  Vec3 com;             // [m] powder centre of mass at t0 + h_short
  double impact_hz = 0, mean_speed = 0;  // main ball-base impacts (> 0.5 m/s) over the long horizon
  std::vector<double> ac;                // alpha_cum on the grid
  double t05 = -1;
  double residual_rel = 0, max_overlap = 0, omega0_dt = 0;
};

Vec3 com_of(const Simulation& s) {
  Vec3 c;
  const auto X = s.x(), Y = s.y(), Z = s.z();
  for (int i = 0; i < s.particle_count(); ++i) c.x += X[i], c.y += Y[i], c.z += Z[i];
  const double n = std::max(1, s.particle_count());
  return {c.x / n, c.y / n, c.z / n};
}

double dist(Vec3 a, Vec3 b) { return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z)); }

// Least-squares slope of log(err) against log(dt).
double order(const std::vector<std::pair<double, double>>& pts) {
  std::vector<std::pair<double, double>> p;
  for (auto [d, e] : pts)
    if (e > 0 && std::isfinite(e)) p.emplace_back(std::log(d), std::log(e));
  if (p.size() < 2) return std::nan("");
  double mx = 0, my = 0;
  for (auto [x, y] : p) mx += x, my += y;
  mx /= p.size(), my /= p.size();
  double sxy = 0, sxx = 0;
  for (auto [x, y] : p) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
  return sxx > 0 ? sxy / sxx : std::nan("");
}

// The study's common ground: every run branches from one relaxed state at t0 (docs/accuracy.md).
struct Study {
  Scene base;
  double t0 = 0;              // [s] branch point
  std::vector<double> state0;  // engine state at t0
  SimOptions opt;
  ReactionParams rp;
  double grid = 1e-3;         // [s] alpha_cum grid
  int ng = 0;                 // grid points over the long horizon
};

Study relaxed_study(const Scene& base, double dt_coarse, double h_long, int threads) {
  Study st;
  st.base = base;
  st.t0 = std::round(2.0 * base.period_s() / dt_coarse) * dt_coarse;
  std::fprintf(stderr, "convergence: relaxing %s to t0 = %g s at its own dt (%g s, %s walls)\n", base.name.c_str(), st.t0,
               base.dt_s, wall_scheme_name(base.wall_scheme));
  st.opt.threads = threads;
  st.opt.energy_balance = true;
  st.opt.track_ball_contacts = true;
  {
    Simulation sim(base, st.opt);
    StepLoop().advance(sim, std::lround(st.t0 / base.dt_s));
    st.state0 = sim.save_state();
  }
  st.rp = ReactionParams::from(base);
  st.rp.t_relax_s = st.t0;  // ignition at the first compressing impact after the branch point
  st.ng = static_cast<int>(std::floor(h_long / st.grid + 1e-9)) + 1;
  return st;
}

// One run of the study with `scheme` walls at `dt` over `horizon` after the branch point.
Sample run_sample(const Study& st, const std::string& scheme, double dt, double horizon, double h_short) {
  const Scene& base = st.base;
  const double t0 = st.t0, grid = st.grid;
  const int ng = st.ng;
  const SimOptions& opt = st.opt;
  const ReactionParams& rp = st.rp;
  const std::vector<double>& state0 = st.state0;
  Sample smp;
  smp.scheme = scheme;
  smp.dt = dt;
  Scene s = base;
  s.dt_s = dt;
  s.wall_scheme = scheme == "exact" ? WallScheme::Exact : WallScheme::Explicit;
  for (const auto& r : stability_report(s, false)) {
    smp.omega0_dt = std::max(smp.omega0_dt, r.analysis.omega0_dt);
    if (r.refuses()) {
      char b[160];
      std::snprintf(b, sizeof b, "refused: %s unstable (largest stable dt %.3g s)", pair_class_name(r.cls), r.analysis.explicit_dt_max);
      smp.status = b;
    }
  }
  if (smp.status != "ok") return smp;
  const auto w0 = StudyClock::now();
  Simulation sim(s, opt);
  sim.load_state(std::lround(t0 / dt), state0, std::lround(t0 / base.dt_s));
  ImpactLog impacts(s.impact_gap_m);
  OnlineReaction reaction(rp, s.particle_count, s.particle_radius_m(), s.seed);
  const long n_short = std::lround((t0 + h_short) / dt), n_end = std::lround((t0 + horizon) / dt);
  StepLoop loop;
  loop.add(Trigger::always(), [&](const Simulation& sm) { impacts.after_step(sm); });
  loop.add(Trigger::always(), [&](const Simulation& sm) { reaction.after_step(sm, &impacts); });
  loop.add(Trigger::at({n_short}), [&](const Simulation& sm) { smp.ball = sm.ball_position(), smp.com = com_of(sm); });
  try {
    loop.advance(sim, n_end);
  } catch (const NonFiniteError& e) {
    smp.status = std::string("non-finite: ") + e.what();
  }
  // alpha_cum(t) depends only on the ignitions up to t, so the grid is taken from the final result
  const ReactionResult res = reaction.result();
  for (int k = 0; k < ng && t0 + k * grid <= sim.time_s() + 0.5 * dt; ++k) smp.ac.push_back(res.alpha_cum(t0 + k * grid));
  smp.wall_s = std::chrono::duration<double>(StudyClock::now() - w0).count();
  int n = 0;
  double sp = 0;
  for (const auto& im : impacts.impacts())
    if (im.wall < 2 && im.normal_speed_m_s > 0.5) ++n, sp += im.normal_speed_m_s;
  smp.impact_hz = n / horizon;
  smp.mean_speed = n ? sp / n : 0;
  for (int q = 0; q < static_cast<int>(smp.ac.size()); ++q)
    if (smp.ac[q] >= 0.5) {
      smp.t05 = q * grid;
      break;
    }
  const auto& e = sim.energy();
  smp.residual_rel = e.dissipated_j > 0 ? e.max_abs_residual_j / e.dissipated_j : 0;
  for (double o : sim.max_overlap_ratio()) smp.max_overlap = std::max(smp.max_overlap, o);
  return smp;
}

using Points = std::map<std::string, std::map<std::string, std::vector<std::pair<double, double>>>>;

// convergence.csv: errors against the short (a, b) and long (c) references; fills the order and
// work-precision points.
std::string convergence_csv(const std::vector<Sample>& rows, const Sample& ref_short, const Sample* ref_long, Points& pts,
                            Points& wp) {
  std::ostringstream csv;
  csv << "scheme,dt_s,status,wall_time_s,ball_position_error_m,powder_com_error_m,impact_frequency_hz,"
         "impact_frequency_rel_error,mean_impact_speed_m_s,mean_impact_speed_rel_error,t_alpha_cum_0.5_s,"
         "t_alpha_cum_0.5_error_s,alpha_cum_max_error,alpha_cum_l2_error,energy_residual_rel,max_overlap_ratio,max_omega0_dt\n";
  for (const auto& r : rows) {
    csv << r.scheme << ',' << fmt(r.dt) << ",\"" << r.status << "\"";
    if (r.status != "ok") {
      csv << ",,,,,,,,,,,,," << fmt(r.omega0_dt) << '\n';
      continue;
    }
    const double eb = dist(r.ball, ref_short.ball), ec = dist(r.com, ref_short.com);
    double fi = 0, fs_ = 0, t5 = std::nan(""), amax = std::nan(""), al2 = std::nan("");
    if (ref_long && &r != ref_long) {
      fi = ref_long->impact_hz > 0 ? std::abs(r.impact_hz - ref_long->impact_hz) / ref_long->impact_hz : 0;
      fs_ = ref_long->mean_speed > 0 ? std::abs(r.mean_speed - ref_long->mean_speed) / ref_long->mean_speed : 0;
      if (r.t05 >= 0 && ref_long->t05 >= 0) t5 = std::abs(r.t05 - ref_long->t05);
      amax = 0, al2 = 0;
      const std::size_t m = std::min(r.ac.size(), ref_long->ac.size());
      for (std::size_t q = 0; q < m; ++q) {
        const double d = std::abs(r.ac[q] - ref_long->ac[q]);
        amax = std::max(amax, d);
        al2 += d * d;
      }
      al2 = m ? std::sqrt(al2 / m) : std::nan("");
    }
    auto cell = [](double v) { return std::isfinite(v) ? fmt(v) : std::string(""); };
    csv << ',' << fmt(r.wall_s) << ',' << fmt(eb) << ',' << fmt(ec) << ',' << fmt(r.impact_hz) << ',' << cell(ref_long && &r != ref_long ? fi : std::nan(""))
        << ',' << fmt(r.mean_speed) << ',' << cell(ref_long && &r != ref_long ? fs_ : std::nan("")) << ',' << cell(r.t05 >= 0 ? r.t05 : std::nan(""))
        << ',' << cell(t5) << ',' << cell(amax) << ',' << cell(al2) << ',' << fmt(r.residual_rel) << ',' << fmt(r.max_overlap)
        << ',' << fmt(r.omega0_dt) << '\n';
    pts[r.scheme]["ball"].emplace_back(r.dt, eb);
    pts[r.scheme]["com"].emplace_back(r.dt, ec);
    pts[r.scheme]["residual"].emplace_back(r.dt, r.residual_rel);
    if (std::isfinite(al2)) pts[r.scheme]["alpha_l2"].emplace_back(r.dt, al2);
    if (std::isfinite(fi) && ref_long && &r != ref_long) pts[r.scheme]["impact_freq"].emplace_back(r.dt, fi);
    wp[r.scheme]["ball"].emplace_back(r.wall_s, eb);
    wp[r.scheme]["com"].emplace_back(r.wall_s, ec);
    if (std::isfinite(al2) && al2 > 0) wp[r.scheme]["alpha_l2"].emplace_back(r.wall_s, al2);
  }
  return csv.str();
}

void write_orders(const Points& pts, const fs::path& out) {
  std::ostringstream oc;
  oc << "scheme,measure,observed_order\n";
  std::printf("observed convergence orders (slope of log error against log dt):\n");
  for (const auto& [sc, m] : pts)
    for (const auto& [meas, v] : m) {
      const double o = order(v);
      oc << sc << ',' << meas << ',' << (std::isfinite(o) ? fmt(o) : std::string("")) << '\n';
      std::printf("  %-8s %-12s %6.2f\n", sc.c_str(), meas.c_str(), o);
    }
  write_file_atomic(out / "orders.csv", oc.str());
}

void write_work_precision(const Points& wp, const Study& st, const std::vector<double>& dts, double dt_ref, double h_short,
                          double h_long, const fs::path& out) {
  const Scene& base = st.base;
  const double t0 = st.t0;
  Figure f;
  f.cols = 3, f.width_cm = kDoubleColumnCm, f.height_cm = 6.5;
  const char* titles[3] = {"(a) ball position at t<sub>0</sub> + h<sub>short</sub>", "(b) powder centre of mass at t<sub>0</sub> + h<sub>short</sub>",
                           "(c) \u03b1<sub>cum</sub> over the long horizon"};
  const char* keys[3] = {"ball", "com", "alpha_l2"};
  const char* ylabels[3] = {"|x<sub>ball</sub> \u2212 x<sub>ref</sub>| [m]", "|x<sub>com</sub> \u2212 x<sub>com,ref</sub>| [m]", "L<sub>2</sub> error of \u03b1<sub>cum</sub> [\u2013]"};
  for (int k = 0; k < 3; ++k) {
    Panel p;
    p.title = titles[k];
    p.xlabel = "wall time [s]";
    p.ylabel = ylabels[k];
    p.logx = p.logy = true;
    int c = 0;
    for (const auto& [sc, m] : wp) {
      auto it = m.find(keys[k]);
      if (it == m.end()) continue;
      Series s;
      s.label = markup_escape(sc) + " walls";
      for (auto [w, e] : it->second) s.x.push_back(w), s.y.push_back(e);
      s.style = Series::LinePoints;
      s.colour = c++;
      p.series.push_back(s);
    }
    if (p.series.empty()) p.title += "\nno data: no ignition, or no error";
    f.panels.push_back(p);
  }
  char cap[256];
  std::snprintf(cap, sizeof cap, "%s: work-precision from t0 = %g s; h_short = %g s, long horizon %g s; dt from %g to %g s; "
                "reference: exact walls at %g s (a, b) and at %g s (c).", base.name.c_str(), t0, h_short, h_long, dts.front(),
                dts.back(), dt_ref, dts.back());
  f.caption = cap;
  write_figure(f, out / "work_precision");
}

}  // namespace

int convergence_command(const ConvergenceRequest& req) {
  const Scene base = load_scene(req.scene);
  std::vector<double> dts = req.dts;
  std::vector<std::string> schemes = req.schemes;
  const double h_long = req.h_long, h_short = req.h_short;
  const int threads = req.threads;
  const std::string& out_dir = req.out;
  if (dts.empty())
    for (double d = 20e-6; d > 0.3e-6; d *= 0.5) dts.push_back(d);  // 20 us ... 0.3125 us
  std::sort(dts.rbegin(), dts.rend());
  if (schemes.empty()) schemes = {"explicit", "exact"};
  for (const auto& s : schemes)
    if (s != "explicit" && s != "exact") throw SceneError("--schemes: '" + s + "' is unknown; accepted: explicit, exact");
  if (h_short > h_long) throw SceneError("--t-short must not exceed --t-end");
  const fs::path out = out_dir.empty() ? fs::path("out") / "convergence" / base.name : fs::path(out_dir);
  ensure_writable_dir(out);
  const Study st = relaxed_study(base, dts.front(), h_long, threads);
  const double dt_ref = dts.back() / 4;
  std::fprintf(stderr, "convergence: reference, exact walls at dt = %g s over %g s\n", dt_ref, h_short);
  const Sample ref_short = run_sample(st, "exact", dt_ref, h_short, h_short);
  std::vector<Sample> rows;
  for (const auto& sc : schemes)
    for (double dt : dts) {
      std::fprintf(stderr, "convergence: %s walls, dt = %g s over %g s\n", sc.c_str(), dt, h_long);
      rows.push_back(run_sample(st, sc, dt, h_long, h_short));
    }
  // long-horizon reference: the exact scheme at the finest dt of the list
  const Sample* ref_long = nullptr;
  for (const auto& r : rows)
    if (r.scheme == "exact" && r.dt == dts.back() && r.status == "ok") ref_long = &r;
  Points pts, wp;
  write_file_atomic(out / "convergence.csv", convergence_csv(rows, ref_short, ref_long, pts, wp));
  write_orders(pts, out);
  write_work_precision(wp, st, dts, dt_ref, h_short, h_long, out);
  std::printf("wrote %s/ (convergence.csv, orders.csv, work_precision.png, .svg, .pdf)\n", out.string().c_str());
  return kOk;
}

}  // namespace millviz
