// `millviz table1` (runs/table1.h): the sixteen runs as one batch (runs/batch.h), each trajectory's runs in
// sharing order on one lane of a ThreadExecutor, then the table.
#include "table1.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>
#include <vector>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "batch.h"
#include "io.h"
#include "pipeline.h"
#include "progress.h"
#include "run.h"
#include "trajectory_store.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> embedded_runs() {
  std::vector<std::string> names;
  for (const auto& n : embedded_scene_names())
    if (n.rfind("run", 0) == 0) names.push_back(n);
  return names;
}

// Reads the keys file over every run (every message names the file, at its line); returns its text.
std::string checked_keys(const std::string& keys_file) {
  if (!fs::is_regular_file(keys_file)) throw SceneError(keys_file + ": no such keys file (table1 --keys)");
  std::string keys = read_file(keys_file);
  for (const auto& n : embedded_runs()) load_scene_over(n, SceneText{keys_file, keys}, n);
  return keys;
}

// The sixteen runs' scene arguments: the embedded names, or with a keys file each run's variant
// OUT/table1-scenes/runNN.toml: `base = "runNN"` and then the file's text.
std::vector<std::string> table1_scene_args(const fs::path& out, const std::string& keys_file, const std::string& keys) {
  std::vector<std::string> names = embedded_runs();
  if (keys_file.empty()) return names;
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

std::string run_detail(const Scene& s) {
  return "(nu = " + fmt_sig(s.frequency_hz) + " Hz, k = " + fmt_sig(s.rate_constant_per_s) + " 1/s, d_ig = " +
         fmt_sig(s.ignition_gap_m) + " m, alpha_min = " + fmt_sig(s.alpha_min) + ")";
}

// The table on stdout and OUT/table1.csv, the runs by name.
void write_table(const Batch& runs, std::vector<RunSummary> sums, const fs::path& out) {
  std::sort(sums.begin(), sums.end(), [](const auto& a, const auto& b) { return a.scene < b.scene; });
  std::ostringstream t;
  t << "run,nu_hz,k_per_s,d_ig_m,alpha_min,t_alpha_cum_0.1_s,t_alpha_cum_0.5_s,t_alpha_cum_0.9_s,alpha_cum_final,"
       "ignited,wall_time_s,trajectory,end_reason\n";
  std::printf("%-6s %6s %10s %8s %5s %9s %9s %9s %9s %8s %8s  %s\n", "run", "nu[Hz]", "k[1/s]", "d_ig[m]", "amin",
              "t0.1[s]", "t0.5[s]", "t0.9[s]", "a_final", "ignited", "wall[s]", "trajectory");
  auto cell = [](double v) { return v >= 0 ? fmt(v) : std::string(""); };
  auto col = [](double v) {
    char b[32];
    if (v >= 0) std::snprintf(b, sizeof b, "%9.4f", v);
    else std::snprintf(b, sizeof b, "%9s", "-");
    return std::string(b);
  };
  std::map<std::string, const Scene*> scene_of;  // run name -> its scene
  for (const auto& sc : runs.scenes) scene_of[sc.name] = &sc;
  for (const auto& r : sums) {
    const Scene& s = *scene_of.at(r.scene);
    std::printf("%-6s %6.1f %10.4g %8.0e %5.2f %s %s %s %9.4f %8d %8.1f  %s\n", r.scene.c_str(), s.frequency_hz,
                s.rate_constant_per_s, s.ignition_gap_m, s.alpha_min, col(r.t01).c_str(), col(r.t05).c_str(),
                col(r.t09).c_str(), r.alpha_cum_final, r.ignited, r.wall_s, r.source.c_str());
    t << r.scene << ',' << fmt(s.frequency_hz) << ',' << fmt(s.rate_constant_per_s) << ',' << fmt(s.ignition_gap_m) << ','
      << fmt(s.alpha_min) << ',' << cell(r.t01) << ',' << cell(r.t05) << ',' << cell(r.t09) << ','
      << fmt(r.alpha_cum_final) << ',' << r.ignited << ',' << fmt(r.wall_s) << ",\"" << r.source << "\",\""
      << r.end_reason << "\"\n";
  }
  write_file_atomic(out / "table1.csv", t.str());
}

// Estimated costs [s] (progress.h): of each run, of the command's items in the order they start (the
// main lane's runs, then the wait for the runs beside), and of the runs beside the first.
struct Table1Costs {
  std::vector<double> run, items;
  double beside_s = 0;
};
Table1Costs table1_costs(const Batch& runs, const TrajectoryStore& store, const std::vector<std::size_t>& mine, int threads) {
  Table1Costs c;
  c.run = batch_run_costs(runs, store, threads);
  for (std::size_t g = 0; g < runs.groups.size(); ++g)  // beside the first: the log on the engine's thread
    if (std::find(mine.begin(), mine.end(), g) == mine.end())
      for (std::size_t k : runs.groups[g].runs) {
        c.run[k] *= log_on_engine_thread_factor(runs.scenes[k]);
        c.beside_s += c.run[k];
      }
  for (std::size_t g : mine)  // in the order the main lane runs them
    for (std::size_t k : runs.groups[g].runs) c.items.push_back(c.run[k]);
  // the wait: the other lane's whole estimate, its share done counted as it goes (it runs at a lower
  // priority, so most of it is left when the main lane is done)
  if (mine.size() < runs.groups.size()) c.items.push_back(c.beside_s);
  return c;
}

// Run k of group g, on the main lane (its log on a thread of its own, the command's progress line) or beside.
RunRequest table1_run_request(const Batch& runs, std::size_t g, std::size_t k, const Table1Request& req, const fs::path& out,
                              bool main) {
  RunRequest r;
  r.scene_arg = runs.args[k], r.thresholds_m = runs.groups[g].thresholds_m, r.threads = req.threads;
  r.out_dir = out / runs.scenes[k].name, r.verbose = false, r.keep_trajectory = true;
  r.log_thread = main && log_thread_default(req.threads);
  r.progress = main && req.progress;  // the progress line is the main lane's
  return r;
}

// [ms] of estimate the lane beside the first has done: its finished runs (finished_ms, written by that
// lane only) and the share of its current run, kept as one value so that a reader never counts a run twice.
struct BesideDone {
  long finished_ms = 0;
  std::atomic<long> total_ms{0};
  double s() const { return 1e-3 * static_cast<double>(total_ms.load()); }  // [s]
  void progress(double current_ms) { total_ms = finished_ms + std::lround(current_ms); }
  void finished(double run_ms) { finished_ms += std::lround(run_ms), total_ms = finished_ms; }
};

int worst_status(const std::vector<RunSummary>& sums) {  // a run without ignition is a result, not a failure
  int worst = kOk;
  for (const auto& r : sums)
    if (r.status != kOk && r.status != kNoIgnition) worst = r.status;
  return worst;
}

}  // namespace

int table1_command(const Table1Request& req) {
  const fs::path out = req.out.empty() ? fs::path("out") : req.out;
  // every key checked before anything is created (the output folder included)
  const std::string keys = req.keys_file.empty() ? std::string() : checked_keys(req.keys_file);
  ensure_writable_dir(out);
  // With --no-cache, a private cache folder under the output folder still lets the runs of one frequency
  // share their trajectory.
  if (req.no_cache) fs::remove_all(out / "table1-cache");
  TrajectoryStore store(req.no_cache ? out / "table1-cache" : TrajectoryStore::default_dir());
  const Batch runs = make_batch(table1_scene_args(out, req.keys_file, keys));
  // With one engine thread on a machine of several cores, the trajectory with the most runs (the 14.6 Hz
  // one, 9 runs, the longest) runs on this thread with its proximity log on a thread of its own, and the
  // other trajectories' runs beside it on a second lane, their logs on their engines' threads.
  std::vector<double> costs;
  for (const auto& g : runs.groups) costs.push_back(group_cost(g));
  const bool two_lanes = req.threads <= 1 && log_thread_default();
  std::size_t main_runs = 0;
  const auto mine = ThreadExecutor(two_lanes ? 2 : 1).main_jobs(costs);
  for (std::size_t g : mine) main_runs += runs.groups[g].runs.size();
  CommandProgress cp("table1", main_runs + (mine.size() < runs.groups.size() ? 1 : 0), req.progress);
  const Table1Costs est = table1_costs(runs, store, mine, req.threads);
  cp.set_costs(est.items);
  BesideDone beside;
  if (mine.size() < runs.groups.size()) cp.set_beside(est.beside_s, [&] { return beside.s(); });  // ETA: the later lane's end
  ThreadExecutor lanes(two_lanes ? 2 : 1, [&](std::size_t, const std::atomic<bool>& done) {
    cp.start("the other trajectories' " + std::to_string(runs.scenes.size() - main_runs) + " runs", "(run beside the first)");
    while (!done) {  // the ETA reads the lane beside's progress (set_beside)
      cp.tick();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  std::vector<RunSummary> sums(runs.scenes.size());
  const auto t0 = Clock::now();
  lanes.run(costs, [&](std::size_t g, const Lane& lane) {
    TrajectoryStore own(store.dir());  // beside lanes: the same folder, the trajectories in memory their own
    for (std::size_t k : runs.groups[g].runs) {
      RunRequest r = table1_run_request(runs, g, k, req, out, lane.main);
      r.store = lane.main ? &store : &own;
      if (lane.main) r.command = &cp, cp.start(runs.scenes[k].name, run_detail(runs.scenes[k]));
      const double end = expected_end_s(runs.scenes[k]);
      if (!lane.main)  // the share of this run's estimate done, as its simulated time goes to its expected end
        r.on_progress = [&, end, k](double t_s, double) {
          beside.progress(1e3 * est.run[k] * std::min(1.0, t_s / std::max(end, 1e-9)));
        };
      sums[k] = run_scene(r);
      if (lane.main) cp.finish();
      else beside.finished(1e3 * est.run[k]);
    }
    return kOk;
  });
  if (mine.size() < runs.groups.size()) cp.finish();
  write_table(runs, sums, out);
  std::printf("%zu runs from %zu trajectories in %.1f s; table in %s\n", sums.size(), runs.groups.size(), seconds_since(t0),
              (out / "table1.csv").string().c_str());
  return worst_status(sums);
}

}  // namespace millviz
