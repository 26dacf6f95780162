// `millviz ensemble` (README "Ensembles"): N seeds of each run, for one or both contact readings. Every
// (reading, seed, frequency) is one trajectory shared by the reaction parameter sets that use it; runs of
// one trajectory go together, slowest reaction first, so that the others only replay. A finished run is
// never run again (its manifest marks it), so a killed ensemble resumes where it was.
#include <sys/prctl.h>
#include <sys/wait.h>

#include <csignal>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "ensemble.h"
#include "io.h"
#include "pipeline.h"
#include "progress.h"
#include "run_folder.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

// One run of the ensemble: a Table 1 run (or any scene) with a seed and a reading.
struct Member {
  std::string run, reading;
  int seed = 1;
  fs::path scene_file, out;  // the variant scene written for it; its run folder
  Scene scene;
};

// The members sharing one trajectory, slowest reaction (longest horizon) first.
struct Group {
  std::vector<Member> members;
  std::vector<double> thresholds_m;  // every d_ig of the group: one proximity log serves them all
};

std::vector<std::string> expand(const std::vector<std::string>& scenes) {
  std::vector<std::string> out;
  for (const auto& s : scenes) {
    if (s == "table1") {
      for (const auto& n : embedded_scene_names())
        if (n.rfind("run", 0) == 0) out.push_back(n);
    } else {
      out.push_back(s);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The variant scene: the run with [integration] seed and [contacts] reading set, written beside the
// outputs so that every member says exactly what it ran.
Member make_member(const EnsembleRequest& req, const std::string& run, const std::string& reading, int seed) {
  Member m;
  const Scene base = load_scene(run);
  m.run = base.name, m.reading = reading, m.seed = seed;
  const std::string base_ref = base.source.rfind("scenes/", 0) == 0 ? base.name : fs::absolute(run).string();
  const std::string text = "base = \"" + base_ref + "\"\n[integration]\nseed = " + std::to_string(seed) +
                           "\n[contacts]\nreading = \"" + reading + "\"\n";
  const fs::path dir = req.out / "scenes" / reading;
  ensure_writable_dir(dir);
  m.scene_file = dir / (base.name + "-seed" + std::to_string(seed) + ".toml");
  if (!fs::exists(m.scene_file) || read_file(m.scene_file) != text) write_file_atomic(m.scene_file, text);
  m.scene = load_scene(m.scene_file.string());
  m.out = req.out / "runs" / reading / ("seed" + std::to_string(seed)) / base.name;
  return m;
}

std::vector<Group> plan_groups(const EnsembleRequest& req) {
  std::map<std::tuple<std::string, int, double, std::string>, Group> by;  // reading, seed, nu, mechanical hash
  for (const auto& reading : req.readings)
    for (int seed = 1; seed <= req.seeds; ++seed)
      for (const auto& run : expand(req.scenes)) {
        Member m = make_member(req, run, reading, seed);
        Group& g = by[{reading, seed, m.scene.frequency_hz, mechanical_input_hash(m.scene)}];
        if (m.scene.reaction_enabled) g.thresholds_m.push_back(m.scene.ignition_gap_m);
        g.members.push_back(std::move(m));
      }
  std::vector<Group> groups;
  for (auto& [key, g] : by) {
    std::stable_sort(g.members.begin(), g.members.end(), [](const Member& a, const Member& b) {
      return a.scene.rate_constant_per_s < b.scene.rate_constant_per_s;  // slowest reaction first
    });
    std::sort(g.thresholds_m.begin(), g.thresholds_m.end());
    g.thresholds_m.erase(std::unique(g.thresholds_m.begin(), g.thresholds_m.end()), g.thresholds_m.end());
    groups.push_back(std::move(g));
  }
  return groups;
}

bool finished(const Member& m) {
  const fs::path f = m.out / run_files::kManifest;
  if (!fs::exists(f)) return false;
  try {
    return nlohmann::json::parse(read_file(f)).contains("end_reason");
  } catch (const std::exception&) {
    return false;
  }
}

// Runs the groups g with g % jobs == job; one trajectory in memory at a time.
int run_groups(const EnsembleRequest& req, const std::vector<Group>& groups, int job) {
  TrajectoryStore store(TrajectoryStore::default_dir());
  int worst = kOk;
  for (std::size_t g = static_cast<std::size_t>(job); g < groups.size(); g += static_cast<std::size_t>(req.jobs)) {
    fs::path cache_file;
    for (const auto& m : groups[g].members) {
      cache_file = store.file_for(m.scene);
      if (finished(m)) continue;
      RunRequest r;
      r.scene_arg = m.scene_file.string();
      r.threads = req.threads;
      r.out_dir = m.out;
      r.verbose = false;
      r.progress = false;
      r.keep_trajectory = true;
      r.store = &store;
      r.thresholds_m = groups[g].thresholds_m;
      const RunSummary s = run_scene(r);
      if (s.status != kOk && s.status != kNoIgnition) worst = s.status;
    }
    store.forget(cache_file);  // the next trajectory replaces it in memory
    bool all = true;
    for (const auto& m : groups[g].members) all = all && finished(m);
    if (all && !req.keep_logs && fs::exists(cache_file)) fs::remove(cache_file);  // its runs are written
  }
  return worst;
}

// Worker processes, and a progress line over the whole ensemble (runs done of all, ETA) on stderr.
int run_all(const EnsembleRequest& req, const std::vector<Group>& groups) {
  std::vector<const Member*> all;
  for (const auto& g : groups)
    for (const auto& m : g.members) all.push_back(&m);
  auto done = [&] {
    long n = 0;
    for (const Member* m : all) n += finished(*m);
    return n;
  };
  const long done0 = done();
  std::vector<pid_t> kids;
  for (int j = 0; j < req.jobs; ++j) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("ensemble: cannot start a worker process");
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);  // a killed ensemble takes its workers with it
      int code = kRuntimeFailure;
      try {
        code = run_groups(req, groups, j);
      } catch (const SceneError& e) {
        std::fprintf(stderr, "millviz: ensemble worker %d: %s\n", j, e.what()), code = kBadInput;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "millviz: ensemble worker %d: %s\n", j, e.what());
      }
      std::fflush(nullptr);
      _exit(code);
    }
    kids.push_back(pid);
  }
  CommandProgress cp("ensemble", all.size(), req.progress);
  int worst = kOk;
  std::size_t running = kids.size();
  while (running > 0) {
    for (auto& pid : kids) {
      if (pid <= 0) continue;
      int st = 0;
      if (waitpid(pid, &st, WNOHANG) == pid) {
        const int code = WIFEXITED(st) ? WEXITSTATUS(st) : kRuntimeFailure;
        if (code != kOk) worst = code;
        pid = 0, --running;
      }
    }
    cp.set_done(static_cast<std::size_t>(done()), static_cast<std::size_t>(done0));
    if (running > 0) sleep(1);
  }
  cp.end_line();
  return worst;
}

}  // namespace

EnsembleResult run_ensemble(const EnsembleRequest& req_in) {
  EnsembleRequest req = req_in;
  if (req.out.empty()) req.out = fs::path("out") / "ensemble";
  if (req.seeds < 1 || req.seeds > 10000) throw SceneError("--seeds " + std::to_string(req.seeds) + " is out of range; accepted range: 1 <= value <= 10000");
  if (req.jobs < 1 || req.jobs > 256) throw SceneError("--jobs " + std::to_string(req.jobs) + " is out of range; accepted range: 1 <= value <= 256");
  ensure_writable_dir(req.out);
  const std::vector<Group> groups = plan_groups(req);
  std::size_t n = 0;
  for (const auto& g : groups) n += g.members.size();
  std::fprintf(stderr, "ensemble: %zu runs over %zu trajectories (%d seeds, reading %s), %d worker process(es)\n", n,
               groups.size(), req.seeds, req.readings.size() > 1 ? "both" : req.readings[0].c_str(), req.jobs);
  EnsembleResult res;
  res.status = run_all(req, groups);
  std::vector<EnsembleRow> rows;
  for (const auto& g : groups)
    for (const auto& m : g.members) {
      if (!finished(m)) throw std::runtime_error("ensemble: run " + m.out.string() + " did not finish; run the command again to resume");
      rows.push_back(read_member(m.scene, m.run, m.reading, m.seed, m.out));
      res.members.push_back({m.run, m.reading, m.seed, m.out});
    }
  write_ensemble_outputs(rows, req.out);
  return res;
}

int ensemble_command(const EnsembleRequest& req) {
  const auto t0 = Clock::now();
  const EnsembleResult r = run_ensemble(req);
  const fs::path out = req.out.empty() ? fs::path("out") / "ensemble" : req.out;
  std::printf("ensemble: %zu runs in %.1f s; %s/ensemble_runs.csv, ensemble_summary.csv, ensemble_pooled.csv\n",
              r.members.size(), seconds_since(t0), out.string().c_str());
  return r.status;
}

}  // namespace millviz
