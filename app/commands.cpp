// The commands that are not one run: check, list, table1, figures.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include "constants.h"
#include "ensemble.h"
#include "figures.h"
#include "git_revision.h"
#include "io.h"
#include "kinematics.h"
#include "pipeline.h"
#include "progress.h"
#include "run.h"
#include "run_folder.h"
#include "simulation.h"

#ifndef MILLVIZ_VERSION
#define MILLVIZ_VERSION "0.0.0"
#endif

namespace millviz {

namespace fs = std::filesystem;

int check_command(const std::string& scene_arg, double dt_override) {
  Scene s = load_scene(scene_arg);
  if (dt_override > 0) s.dt_s = dt_override;
  std::printf("scene %s (%s)\n  dt = %g s, wall scheme = %s, contact end = %s, reading = %s\n", s.name.c_str(),
              s.source.c_str(), s.dt_s, wall_scheme_name(s.wall_scheme),
              s.contact_end == ContactEnd::ZeroOverlap ? "zero overlap" : "no attraction", s.reading.c_str());
  std::printf("\n%-18s %10s %10s %10s %10s %8s %7s %9s %8s %9s %9s %-8s %6s %12s %8s %9s\n", "class", "kappa",
              "gamma", "m_eff", "omega0", "zeta", "e", "t_c", "w0*dt", "g*dt/m", "set", "scheme", "stable",
              "dt_max_expl", "e(dt)", "t_c(dt)");
  std::printf("%-18s %10s %10s %10s %10s %8s %7s %9s %8s %9s %9s %-8s %6s %12s %8s %9s\n", "", "[kg/s^2]", "[kg/s]",
              "[kg]", "[rad/s]", "[-]", "[-]", "[s]", "[-]", "[-]", "", "", "", "[s]", "[-]", "[s]");
  bool all_stable = true;
  for (const auto& r : stability_report(s)) {
    const auto& a = r.analysis;
    all_stable &= !r.refuses();
    std::printf("%-18s %10.4g %10.4g %10.4g %10.4g %8.4g %7.4f %9.3g %8.3g %9.3g %9s %-8s %6s %12.3g ",
                pair_class_name(r.cls), a.kappa, a.gamma, a.m_eff, a.omega0, a.zeta, a.restitution, a.contact_time,
                a.omega0_dt, a.gamma_dt_m, s.pair_set_name[int(r.cls)].c_str(), r.scheme.c_str(),
                r.stable ? "yes" : (r.occurs ? "NO" : "n/a"), a.explicit_dt_max);  // n/a: cannot occur (no particles)
    if (r.stable) std::printf("%8.4f %9.3g\n", r.at_dt.restitution, r.at_dt.contact_time);
    else std::printf("%8s %9s\n", "-", "-");
  }
  const double vp = kPi / 6 * std::pow(s.particle_diameter_m, 3), vb = kPi / 6 * std::pow(s.ball_diameter_m, 3);
  std::printf("\nimplied densities: powder %.4g kg/m^3, ball %.4g kg/m^3 (mass and diameter are independent inputs)\n",
              s.particle_mass_kg / vp, s.ball_mass_kg / vb);
  const auto mp = vial_motion_params(s);
  const double w = 2 * kPi * s.frequency_hz;
  std::printf("vial: peak centre acceleration %.4g m/s^2 = %.3g g (sampled; L theta0 w^2 = %.4g m/s^2), "
              "stroke 2 L sin(theta0) = %.4g m, peak speed L theta0 w = %.4g m/s\n",
              peak_centre_acceleration(mp), peak_centre_acceleration(mp) / kStandardGravity_m_s2,
              s.arm_length_m * s.theta0_rad * w * w, 2 * s.arm_length_m * std::sin(s.theta0_rad),
              s.arm_length_m * s.theta0_rad * w);
  std::printf("e(dt), t_c(dt): restitution and contact time of one isolated collision with the scheme in use at this dt\n");
  if (!all_stable) {
    try {
      require_stable(s);
    } catch (const UnstableSchemeError& e) {
      std::fprintf(stderr, "millviz: %s\n", e.what());
    }
    return kRefused;
  }
  std::printf("stable: yes\n");
  return kOk;
}

namespace {
// Runs of one trajectory together, the slowest reaction (longest horizon) first, so that the later runs of
// that trajectory only replay on it.
std::vector<std::pair<std::string, Scene>> sharing_order(const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, Scene>> runs;
  for (const auto& n : names) runs.emplace_back(n, load_scene(n));
  std::stable_sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) {
    if (a.second.frequency_hz != b.second.frequency_hz) return a.second.frequency_hz < b.second.frequency_hz;
    return a.second.rate_constant_per_s < b.second.rate_constant_per_s;
  });
  return runs;
}
}  // namespace

namespace {
// The sixteen runs' scene arguments: the embedded names, or with a keys file each run's variant
// OUT/table1-scenes/runNN.toml: `base = "runNN"` and then the file's text, written once the keys have
// been read over every run (a bad key is reported in the keys file, at its line).
std::vector<std::string> table1_scene_args(const fs::path& out, const std::string& keys_file) {
  std::vector<std::string> names;
  for (const auto& n : embedded_scene_names())
    if (n.rfind("run", 0) == 0) names.push_back(n);
  if (keys_file.empty()) return names;
  if (!fs::is_regular_file(keys_file)) throw SceneError(keys_file + ": no such keys file (table1 --keys)");
  const std::string keys = read_file(keys_file);
  for (const auto& n : names) load_scene_over(n, SceneText{keys_file, keys}, n);  // every message names keys_file
  const fs::path dir = out / "table1-scenes";
  ensure_writable_dir(dir);
  std::vector<std::string> args;
  for (const auto& n : names) {
    const fs::path f = dir / (n + ".toml");
    write_file_atomic(f, "base = \"" + n + "\"\n" + keys);
    args.push_back(f.string());
  }
  return args;
}
}  // namespace

int table1_command(int threads, const std::string& out_dir, bool no_cache, bool progress, const std::string& keys_file) {
  // Sixteen runs over three trajectories (one per frequency). With --no-cache, a private cache folder under
  // the output folder still lets the runs of one frequency share their trajectory.
  const fs::path out = out_dir.empty() ? fs::path("out") : fs::path(out_dir);
  if (!keys_file.empty()) {  // every key checked before anything is created (the output folder included)
    if (!fs::is_regular_file(keys_file)) throw SceneError(keys_file + ": no such keys file (table1 --keys)");
    const std::string keys = read_file(keys_file);
    for (const auto& n : embedded_scene_names())
      if (n.rfind("run", 0) == 0) load_scene_over(n, SceneText{keys_file, keys}, n);
  }
  ensure_writable_dir(out);
  if (no_cache) fs::remove_all(out / "table1-cache");
  TrajectoryStore store(no_cache ? out / "table1-cache" : TrajectoryStore::default_dir());
  const auto runs = sharing_order(table1_scene_args(out, keys_file));  // (scene argument, scene)
  std::map<std::string, std::vector<std::size_t>> by_trajectory;  // mechanical input hash -> its runs, in order
  for (std::size_t k = 0; k < runs.size(); ++k) by_trajectory[mechanical_input_hash(runs[k].second)].push_back(k);
  // Each trajectory's proximity log has every d_ig of its runs (for the embedded runs, what
  // shared_proximity_thresholds finds; with --keys, the variants share no embedded scene's trajectory).
  std::vector<std::vector<double>> thresholds(runs.size());
  for (const auto& [hash, ks] : by_trajectory) {
    std::vector<double> d;
    for (std::size_t k : ks)
      if (runs[k].second.reaction_enabled) d.push_back(runs[k].second.ignition_gap_m);
    std::sort(d.begin(), d.end());
    d.erase(std::unique(d.begin(), d.end()), d.end());
    for (std::size_t k : ks) thresholds[k] = d;
  }
  // With one engine thread on a machine of several cores, the trajectory with the most runs (the 14.6 Hz
  // one, 9 runs, the longest) runs here with its proximity log on a thread of its own, and the other
  // trajectories' runs run one after another beside it on a second thread at a lower priority (nice +3),
  // their logs on their engines' threads, in what the first leaves of the cores. Each trajectory's runs
  // are computed by one thread in the same order either way, so the outputs are the same; only the wall
  // time changes (docs/speed.md).
  std::vector<std::size_t> first(runs.size()), beside;
  std::iota(first.begin(), first.end(), std::size_t{0});
  if (threads <= 1 && log_thread_default() && by_trajectory.size() > 1) {
    const auto most = std::max_element(by_trajectory.begin(), by_trajectory.end(),
                                       [](const auto& a, const auto& b) { return a.second.size() < b.second.size(); });
    first = most->second;
    for (std::size_t k = 0; k < runs.size(); ++k)
      if (std::find(first.begin(), first.end(), k) == first.end()) beside.push_back(k);
  }
  std::vector<RunSummary> sums(runs.size());
  auto request = [&](std::size_t k, bool main_thread) {
    RunRequest r;
    r.scene_arg = runs[k].first;
    r.thresholds_m = thresholds[k];
    r.threads = threads;
    r.out_dir = out / runs[k].second.name;
    r.verbose = false;
    r.keep_trajectory = true;
    r.log_thread = main_thread && log_thread_default(threads);
    r.store = &store;
    return r;
  };
  const auto t0 = Clock::now();
  CommandProgress cp("table1", first.size() + (beside.empty() ? 0 : 1), progress);
  std::exception_ptr beside_failure;
  std::thread other;
  if (!beside.empty())
    other = std::thread([&] {
      // this thread only (Linux: nice is per thread; a refusal leaves it at the default); +3 measured best of
      // 0, +3 and +10 (docs/speed.md)
      setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 3);
      try {
        TrajectoryStore own(store.dir());  // the same folder; the trajectories it holds in memory are its own
        for (std::size_t k : beside) {
          RunRequest r = request(k, false);
          r.store = &own;
          r.progress = false;  // the progress line is the first thread's
          sums[k] = run_scene(r);
        }
      } catch (...) {
        beside_failure = std::current_exception();
      }
    });
  try {
    for (std::size_t k : first) {
      const Scene& s = runs[k].second;
      RunRequest r = request(k, true);
      r.progress = progress;
      r.command = &cp;
      cp.start(s.name, "(nu = " + fmt_sig(s.frequency_hz) + " Hz, k = " + fmt_sig(s.rate_constant_per_s) + " 1/s, d_ig = " +
                                  fmt_sig(s.ignition_gap_m) + " m, alpha_min = " + fmt_sig(s.alpha_min) + ")");
      sums[k] = run_scene(r);
      cp.finish();
    }
  } catch (...) {
    if (other.joinable()) other.join();
    throw;
  }
  if (other.joinable()) {
    cp.start("the other trajectories' " + std::to_string(beside.size()) + " runs", "(run beside the first)");
    other.join();
    cp.finish();
  }
  if (beside_failure) std::rethrow_exception(beside_failure);
  std::sort(sums.begin(), sums.end(), [](const auto& a, const auto& b) { return a.scene < b.scene; });
  std::ostringstream t;
  t << "run,nu_hz,k_per_s,d_ig_m,alpha_min,t_alpha_cum_0.1_s,t_alpha_cum_0.5_s,t_alpha_cum_0.9_s,alpha_cum_final,"
       "ignited,wall_time_s,trajectory,end_reason\n";
  std::printf("%-6s %6s %10s %8s %5s %9s %9s %9s %9s %8s %8s  %s\n", "run", "nu[Hz]", "k[1/s]", "d_ig[m]", "amin",
              "t0.1[s]", "t0.5[s]", "t0.9[s]", "a_final", "ignited", "wall[s]", "trajectory");
  auto cell = [](double v) { return v >= 0 ? fmt(v) : std::string(""); };
  std::map<std::string, const Scene*> scene_of;  // run name -> its scene
  for (const auto& [arg, sc] : runs) scene_of[sc.name] = &sc;
  for (const auto& r : sums) {
    const Scene& s = *scene_of.at(r.scene);
    auto col = [](double v) {
      char b[32];
      if (v >= 0) std::snprintf(b, sizeof b, "%9.4f", v);
      else std::snprintf(b, sizeof b, "%9s", "-");
      return std::string(b);
    };
    std::printf("%-6s %6.1f %10.4g %8.0e %5.2f %s %s %s %9.4f %8d %8.1f  %s\n", r.scene.c_str(), s.frequency_hz,
                s.rate_constant_per_s, s.ignition_gap_m, s.alpha_min, col(r.t01).c_str(), col(r.t05).c_str(),
                col(r.t09).c_str(), r.alpha_cum_final, r.ignited, r.wall_s, r.source.c_str());
    t << r.scene << ',' << fmt(s.frequency_hz) << ',' << fmt(s.rate_constant_per_s) << ',' << fmt(s.ignition_gap_m) << ','
      << fmt(s.alpha_min) << ',' << cell(r.t01) << ',' << cell(r.t05) << ',' << cell(r.t09) << ','
      << fmt(r.alpha_cum_final) << ',' << r.ignited << ',' << fmt(r.wall_s) << ",\"" << r.source << "\",\""
      << r.end_reason << "\"\n";
  }
  write_file_atomic(out / "table1.csv", t.str());
  std::printf("%zu runs from %zu trajectories in %.1f s; table in %s\n", sums.size(), by_trajectory.size(),
              seconds_since(t0), (out / "table1.csv").string().c_str());
  int worst = kOk;
  for (const auto& r : sums)
    if (r.status != kOk && r.status != kNoIgnition) worst = r.status;
  return worst;
}

namespace {
std::set<int> parse_figures(const std::vector<std::string>& which) {
  std::set<int> want;
  for (const auto& w : which) {
    if (w == "all") {
      for (const auto& r : figure_recipes()) want.insert(r.number);
      continue;
    }
    int n = 0;
    try {
      n = std::stoi(w);
    } catch (...) {
    }
    if (n < 2 || n > 6 || std::to_string(n) != w)
      throw SceneError("figure '" + w + "' does not exist; accepted: 2, 3, 4, 5, 6 or all");
    want.insert(n);
  }
  if (want.empty())
    for (const auto& r : figure_recipes()) want.insert(r.number);
  return want;
}
}  // namespace

int figures_seeds_command(const FiguresSeedsRequest& req) {
  const std::set<int> want = parse_figures(req.which);
  const fs::path out = req.out.empty() ? fs::path("out") / "figures" : req.out;
  ensure_writable_dir(out);
  // the whole Table 1 ensemble, not only the figures' runs: its ensemble.md, shared with `millviz ensemble
  // table1`, and validate.md then score every claim (the other runs share the figures' trajectories)
  EnsembleRequest e;
  e.scenes = {"table1"};
  if (!want.count(3) && !want.count(4) && !want.count(5) && !want.count(6))
    throw SceneError("figure 2 has no seed bands; ask for 3, 4, 5, 6 or all with --seeds");
  e.seeds = req.seeds, e.readings = req.readings, e.jobs = req.jobs, e.threads = req.threads;
  e.progress = req.progress;
  e.out = req.ensemble.empty() ? fs::path("out") / "ensemble" : req.ensemble;
  const auto t0 = Clock::now();
  const EnsembleResult res = run_ensemble(e);
  CommandProgress cp("figures", req.readings.size() * (want.size() - want.count(2)), req.progress);
  for (const auto& reading : req.readings) {
    std::map<std::string, std::vector<RunData>> runs;
    for (const auto& m : res.members)
      if (m.reading == reading) runs[m.run].push_back(load_run(m.run, m.dir));
    const fs::path dir = out / ("seeds-" + reading);
    ensure_writable_dir(dir);
    std::ostringstream idx;
    idx << "# millviz figures over " << req.seeds << " seeds, " << reading << " reading\n\nmillviz " MILLVIZ_VERSION " ("
        MILLVIZ_GIT_REVISION "). Line: median over the seeds; band: 5-95 % of the seeds. Runs: " << e.out.string() << "/runs/"
        << reading << "/.\n\n";
    for (int n : want) {
      if (n == 2) continue;
      cp.start("figure " + std::to_string(n), "over " + std::to_string(req.seeds) + " seeds (" + reading + ")");
      const FigureOutput o = make_band_figure(n, runs, dir);
      cp.finish();
      idx << "## Figure " << n << "\n\n![Figure " << n << "](" << o.files[0] << ")\n\n" << o.caption << "\n\nFiles:";
      for (const auto& f : o.files) idx << " [" << f << "](" << f << ")";
      idx << "\n\n";
    }
    write_file_atomic(dir / "index.md", idx.str());
  }
  const std::vector<ClaimRow> claims = ensemble_claims(res.rows);
  write_file_atomic(out / "validate.md",
                    "# Checks against the paper, over " + std::to_string(req.seeds) + " seeds\n\nWritten by `millviz figures --seeds` from the "
                    "ensemble in " + e.out.string() + " (its ensemble.md has the per-run medians and intervals) by the claims module "
                    "(validation/claims.h, docs/claims.md); claims.json holds the same rows. Bold: the primary definition, whose verdict "
                    "is the claim's; the others are the alternatives the paper's words allow.\n\n" + claims_markdown(claims));
  write_file_atomic(out / "claims.json", claims_json(claims));
  std::printf("wrote %s/seeds-*/ and validate.md (figures over %d seeds) in %.1f s\n", out.string().c_str(), req.seeds, seconds_since(t0));
  return res.status;
}

namespace {
// A run of `figures`, drawn with the scenes' seed, or, when it dies out with it (fewer than
// kDiesOutBelowIgnited particles ignited), with the first seed that spreads: the scenes' seed, then 1, 2,
// ... (kFallbackSeeds tried in all). When every seed tried dies out, the scenes' seed is drawn. The note
// says which seed is drawn and how many of those tried died out (index.md "Seeds", the panels' labels).
struct DrawnRun {
  RunData data;
  RunSummary sum;              // of the drawn run
  fs::path scene_seed_dir;     // the run folder of the scenes' seed (what the one-seed claims read)
  std::string tried_text;      // the seeds tried, in order
};
DrawnRun run_drawn_seed(const std::string& n, const Scene& s, const fs::path& out, int threads, bool progress,
                        TrajectoryStore& store, CommandProgress& cp) {
  constexpr int kFallbackSeeds = 16;
  const int own = static_cast<int>(s.seed);
  std::vector<std::pair<int, fs::path>> tried;  // seed, run folder
  RunSummary first, sum;
  for (int k = 0; k < kFallbackSeeds; ++k) {
    const int seed = k == 0 ? own : (k < own ? k : k + 1);  // the scenes' seed, then 1, 2, ... without it
    const fs::path dir = out / "runs" / (k == 0 ? n : n + "-seed" + std::to_string(seed));
    RunRequest r;
    r.scene_arg = n;
    if (k > 0) {  // a variant scene file: the run with another seed
      ensure_writable_dir(dir);
      write_file_atomic(dir / "scene.toml", "base = \"" + n + "\"\n\n[integration]\nseed = " + std::to_string(seed) + "\n");
      r.scene_arg = (dir / "scene.toml").string();
    }
    r.threads = threads, r.out_dir = dir, r.verbose = false, r.keep_trajectory = true;
    r.log_thread = log_thread_default(threads);
    r.engine_on_log_core = true;  // the runs go one after another: nothing else uses the log's core before the log
    r.store = &store, r.progress = progress, r.command = &cp;
    cp.start("run " + n + (k ? " seed " + std::to_string(seed) : ""));
    sum = run_scene(r);
    cp.finish();
    if (sum.status != kOk && sum.status != kNoIgnition) throw std::runtime_error("run " + n + " failed: " + sum.end_reason);
    if (k == 0) first = sum;
    tried.emplace_back(seed, dir);
    if (!dies_out(sum.ignited)) break;
  }
  DrawnRun d;
  const bool spread = !dies_out(sum.ignited);
  const auto& [seed, dir] = spread ? tried.back() : tried.front();
  d.data = load_run(n, dir);
  d.data.scene.seed = static_cast<std::uint64_t>(seed);
  d.sum = spread ? sum : first;
  d.scene_seed_dir = tried.front().second;
  for (const auto& t : tried) d.tried_text += " " + std::to_string(t.first);
  const std::string m = std::to_string(spread ? tried.size() - 1 : tried.size()), of = std::to_string(tried.size());
  if (tried.size() > 1)
    d.data.seed_note = spread ? "seed " + std::to_string(seed) + "; dies out in " + m + " of the " + of + " seeds tried"
                              : "seed " + std::to_string(seed) + "; dies out in all " + of + " seeds tried";
  return d;
}
}  // namespace

int figures_command(const std::vector<std::string>& which, const std::string& out_dir, int threads, bool progress) {
  const std::set<int> want = parse_figures(which);
  const fs::path out = out_dir.empty() ? fs::path("out") / "figures" : fs::path(out_dir);
  ensure_writable_dir(out);
  // plan: only the runs the requested figures name, slowest reaction of each trajectory first
  std::set<std::string> names;
  for (const auto& r : figure_recipes())
    if (want.count(r.number)) names.insert(r.runs.begin(), r.runs.end());
  if (want.size() == figure_recipes().size()) names.insert("run03");  // `figures all`: every run the claims compare
  const auto runs = sharing_order(std::vector<std::string>(names.begin(), names.end()));
  const auto t0 = Clock::now();
  TrajectoryStore store(TrajectoryStore::default_dir());
  std::map<std::string, RunData> data;
  std::ostringstream runs_md, seeds_md;
  // progress over the runs and then the figures (a figure takes seconds; a run up to minutes)
  CommandProgress cp("figures", runs.size() + want.size(), progress);
  std::vector<RunRecord> records;
  for (const auto& [n, s] : runs) {
    const DrawnRun dr = run_drawn_seed(n, s, out, threads, progress, store, cp);
    if (!dr.data.seed_note.empty()) seeds_md << "- " << n << ": " << dr.data.seed_note << " (tried in this order:" << dr.tried_text << ")\n";
    records.push_back(read_run_record(s, n, static_cast<int>(s.seed), dr.scene_seed_dir));  // the claims: the scenes' seed only
    const RunSummary& sum = dr.sum;
    data.emplace(n, dr.data);
    runs_md << "| " << n << " | " << s.frequency_hz << " | " << s.rate_constant_per_s << " | " << s.ignition_gap_m << " | "
            << s.alpha_min << " | " << dr.data.scene.seed << " | " << sum.source << " | " << fmt(std::round(sum.wall_s * 10) / 10) << " | "
            << sum.end_reason << " |\n";
  }
  std::ostringstream idx;
  idx << "# millviz figures\n\nmillviz " MILLVIZ_VERSION " (" MILLVIZ_GIT_REVISION "). Paper: Cincotti et al., Figures 2-6. "
         "Each figure has a PNG, an SVG, a PDF and the CSV of exactly the plotted data.\n\n";
  for (int n : want) {
    cp.start("figure " + std::to_string(n));
    const auto o = make_figure(n, data, out);
    cp.finish();
    idx << "## Figure " << n << "\n\n![Figure " << n << "](fig" << n << ".png)\n\n" << o.caption << "\n\nFiles:";
    for (const auto& f : o.files) idx << " [" << f << "](" << f << ")";
    idx << "\n\n";
  }
  idx << "## Seeds\n\nEach run is drawn with the embedded scenes' seed; a run that dies out with it (fewer than "
      << kDiesOutBelowIgnited << " particles ignited) is drawn with the first seed that spreads, trying the scenes' seed, "
         "then 1, 2, 3, ... (at most 16 seeds; when all die out, the scenes' seed is drawn), and its label says so. "
         "validate.md scores the scenes' seed only.\n\n" << (seeds_md.str().empty() ? std::string("No run died out.\n") : seeds_md.str())
      << "\n## Runs used\n\n| run | nu [Hz] | k [1/s] | d_ig [m] | alpha_min | seed | trajectory | wall time [s] | end |\n"
         "|---|---|---|---|---|---|---|---|---|\n" << runs_md.str() << "\nRun outputs (manifests with every parameter): `runs/<run>/`. "
         "Checks against the paper: [validate.md](validate.md).\n";
  write_file_atomic(out / "index.md", idx.str());
  const std::vector<ClaimRow> claims = evaluate_claims(records);
  write_file_atomic(out / "validate.md",
                    "# Checks against the paper, one seed\n\nThe paper's claims measured on the runs of these figures (the seeds in "
                    "index.md) by the claims module (validation/claims.h, docs/claims.md), the same code that scores an ensemble; "
                    "claims.json holds the same rows. One seed is one chaotic realisation: a rule that needs an interval over seeds "
                    "says \"single realisation\" (run `millviz figures all --seeds 16`). Bold: the primary definition, whose verdict "
                    "is the claim's.\n\n" + claims_markdown(claims));
  write_file_atomic(out / "claims.json", claims_json(claims));
  std::printf("wrote %s/ (index.md, validate.md, %zu figures) in %.1f s\n", out.string().c_str(), want.size(), seconds_since(t0));
  return kOk;
}

int list_command() {
  std::printf("%-8s %8s %12s %10s %9s  %s\n", "scene", "nu[Hz]", "k[1/s]", "d_ig[m]", "alpha_min", "description");
  for (const auto& n : embedded_scene_names()) {
    Scene s = load_scene(n);
    std::printf("%-8s %8.3g %12.4g %10.3g %9.3g  %s\n", n.c_str(), s.frequency_hz, s.rate_constant_per_s,
                s.ignition_gap_m, s.alpha_min, s.description.c_str());
  }
  return kOk;
}

}  // namespace millviz
