// `millviz ensemble` (docs/clusters.md): N seeds of each run, for one or both contact readings. Every
// (reading, seed, frequency) is one trajectory shared by the reaction parameter sets that use it: one task
// of the plan (runs/ensemble_plan.cpp). Locally the command makes the plan, runs its tasks in worker
// processes and collects them; with --plan or --slurm it writes the plan (and the sbatch file) only.
// A finished run is never run again (its manifest marks it), so a killed ensemble resumes where it was.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <thread>
#include <nlohmann/json.hpp>

#include "batch.h"
#include "ensemble.h"
#include "io.h"
#include "pipeline.h"
#include "progress.h"
#include "run.h"
#include "run_folder.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

long finished_runs(const EnsemblePlan& plan) {
  long n = 0;
  for (const auto& t : plan.tasks)
    for (const auto& m : t.members) {
      const fs::path f = m.out / run_files::kManifest;
      if (!fs::exists(f)) continue;
      try {
        n += nlohmann::json::parse(read_file(f)).contains("end_reason");
      } catch (const std::exception&) {
      }
    }
  return n;
}

// The tasks in forked worker processes (ProcessExecutor, batch.h: one trajectory in memory at a time per
// worker, the costliest task first). Which worker runs a task does not change its outputs. A progress
// line over the whole ensemble (runs done of all, ETA) on stderr.
int run_all(const EnsemblePlan& plan, int jobs, bool progress) {
  std::size_t all = 0;
  for (const auto& t : plan.tasks) all += t.members.size();
  const long done0 = finished_runs(plan);
  // a core for each worker's log beside the workers' engines: each records its log on a thread of its own
  const bool log_thread = log_thread_default(plan.threads, jobs);
  // longest first: the longer horizon, then the more members (the 14.6 Hz trajectory of Table 1 holds 9
  // runs and costs 9 to 15 times the 11.6 Hz one)
  std::vector<double> costs;
  for (const auto& t : plan.tasks) costs.push_back(t.horizon_s * static_cast<double>(t.members.size()));
  CommandProgress cp("ensemble", all, progress);
  ProcessExecutor workers(jobs, [&] { cp.set_done(static_cast<std::size_t>(finished_runs(plan)), static_cast<std::size_t>(done0)); });
  const int worst = workers.run(costs, [&](std::size_t k, const Lane&) {
    return run_task(plan, static_cast<int>(k), plan.threads, false, log_thread);
  });
  cp.end_line();
  return worst;
}

std::size_t run_count(const EnsemblePlan& p) {
  std::size_t n = 0;
  for (const auto& t : p.tasks) n += t.members.size();
  return n;
}

}  // namespace

EnsembleResult run_ensemble(const EnsembleRequest& req) {
  const EnsemblePlan made = make_plan(req);
  write_plan(made);
  const EnsemblePlan plan = load_plan(made.dir, true);  // exactly what `millviz task` and `millviz collect` read
  std::fprintf(stderr, "ensemble: %zu runs over %zu trajectories (%d seeds, reading %s), %d worker process(es)\n", run_count(plan),
               plan.tasks.size(), req.seeds, req.readings.size() > 1 ? "both" : req.readings[0].c_str(), req.jobs);
  EnsembleResult res;
  res.status = run_all(plan, req.jobs, req.progress);
  const Collected c = collect_plan(plan);
  if (!c.complete) {
    for (const auto& s : c.missing) std::fprintf(stderr, "millviz: %s\n", s.reason.c_str());
    throw std::runtime_error("ensemble: " + std::to_string(c.missing.size()) + " of " + std::to_string(plan.tasks.size()) +
                             " tasks did not finish; run the command again to resume");
  }
  if (c.status != kOk) res.status = c.status;
  res.members = c.members;
  res.rows = c.rows;
  return res;
}

int ensemble_command(const EnsembleRequest& req) {
  const auto t0 = Clock::now();
  if (req.plan_only) {
    const EnsemblePlan plan = make_plan(req);
    std::vector<int> all;
    for (const auto& t : plan.tasks) all.push_back(t.index);
    const std::string sbatch = plan.slurm ? sbatch_text(plan, *plan.slurm, all) : std::string();  // checks the folder's path first
    write_plan(plan);
    std::printf("ensemble: plan of %zu runs in %zu tasks (one per trajectory): %s; cache %s\n", run_count(plan), plan.tasks.size(),
                (plan.dir / "plan.json").string().c_str(), plan.cache.string().c_str());
    if (!plan.slurm) {
      std::printf("run task i with: millviz task %s <i>   (0 <= i <= %zu); then: millviz collect %s\n", plan.dir.string().c_str(),
                  plan.tasks.size() - 1, plan.dir.string().c_str());
      return kOk;
    }
    const fs::path f = plan.dir / "sweep.sbatch";
    SlurmExecutor slurm(f, [&](const std::vector<int>& jobs) { return sbatch_text(plan, *plan.slurm, jobs); }, req.submit);
    slurm.run(std::vector<double>(plan.tasks.size(), 1.0), {});  // job k is task k
    std::string spec = array_spec(all);
    if (plan.slurm->max_running > 0) spec.append("%").append(std::to_string(plan.slurm->max_running));
    std::printf("ensemble: wrote %s (array %s)\n", f.string().c_str(), spec.c_str());
    if (!req.submit) {
      std::printf("submit it with: sbatch %s; then: millviz collect %s\n", f.string().c_str(), plan.dir.string().c_str());
      return kOk;
    }
    std::printf("slurm job %s submitted: %zu tasks, array %s; logs in %s/logs/; then: millviz collect %s\n", slurm.job_id().c_str(), all.size(),
                spec.c_str(), plan.dir.string().c_str(), plan.dir.string().c_str());
    return kOk;
  }
  const EnsembleResult r = run_ensemble(req);
  const fs::path out = req.out.empty() ? fs::path("out") / "ensemble" : req.out;
  std::printf("ensemble: %zu runs in %.1f s; %s/ensemble_runs.csv, ensemble_summary.csv, ensemble_pooled.csv\n",
              r.members.size(), seconds_since(t0), out.string().c_str());
  return r.status;
}

}  // namespace millviz
