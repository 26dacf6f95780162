// `millviz ensemble` (docs/clusters.md): N seeds of each run, for one or both contact readings. Every
// (reading, seed, frequency) is one trajectory shared by the reaction parameter sets that use it: one task
// of the plan (app/ensemble_plan.cpp). Locally the command makes the plan, runs its tasks in worker
// processes and collects them; with --plan or --slurm it writes the plan (and the sbatch file) only.
// A finished run is never run again (its manifest marks it), so a killed ensemble resumes where it was.
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>

#include <csignal>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <new>
#include <numeric>
#include <thread>
#include <nlohmann/json.hpp>

#if defined(MILLVIZ_SANITIZE)
#include <sanitizer/lsan_interface.h>  // workers end with _exit, which skips LeakSanitizer's check at exit
#endif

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

// Worker processes sharing one queue of the tasks (one trajectory in memory at a time per worker): a worker
// that finishes claims the next unclaimed task, the longest first, so no worker sits idle while another
// still has tasks waiting. Which worker runs a task does not change its outputs. A progress line over the
// whole ensemble (runs done of all, ETA) on stderr.
int run_all(const EnsemblePlan& plan, int jobs, bool progress) {
  std::size_t all = 0;
  for (const auto& t : plan.tasks) all += t.members.size();
  const long done0 = finished_runs(plan);
  // a core for each worker's log beside the workers' engines: each records its log on a thread of its own
  const bool log_thread = log_thread_default(plan.threads, jobs);
  std::vector<std::size_t> order(plan.tasks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Longest first, so that the last task to finish is a short one: the longer horizon first, then the
  // more members (the 14.6 Hz trajectory of Table 1 holds 9 runs and costs 9 to 15 times the 11.6 Hz one).
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const PlanTask &ta = plan.tasks[a], &tb = plan.tasks[b];
    if (ta.horizon_s != tb.horizon_s) return ta.horizon_s > tb.horizon_s;
    return ta.members.size() > tb.members.size();
  });
  // the queue's head: an atomic counter in memory shared with the forked workers
  void* shm = mmap(nullptr, sizeof(std::atomic<std::size_t>), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shm == MAP_FAILED) throw std::runtime_error("ensemble: cannot map the workers' shared task counter");
  static_assert(std::atomic<std::size_t>::is_always_lock_free, "the shared task counter must be lock-free across processes");
  auto* next = new (shm) std::atomic<std::size_t>(0);
  std::vector<pid_t> kids;
  for (int j = 0; j < jobs; ++j) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("ensemble: cannot start a worker process");
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);  // a killed ensemble takes its workers with it
      int code = kOk;
      try {
        for (std::size_t k = next->fetch_add(1); k < order.size(); k = next->fetch_add(1)) {
          const int c = run_task(plan, static_cast<int>(order[k]), plan.threads, false, log_thread);
          if (c != kOk) code = c;
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "millviz: ensemble worker %d: %s\n", j, e.what()), code = kRuntimeFailure;
      }
      std::fflush(nullptr);
#if defined(MILLVIZ_SANITIZE)
      if (__lsan_do_recoverable_leak_check() != 0 && code == kOk) code = kRuntimeFailure;  // a leak fails the worker
#endif
      _exit(code);
    }
    kids.push_back(pid);
  }
  CommandProgress cp("ensemble", all, progress);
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
    cp.set_done(static_cast<std::size_t>(finished_runs(plan)), static_cast<std::size_t>(done0));
    if (running > 0) sleep(1);
  }
  cp.end_line();
  munmap(shm, sizeof(std::atomic<std::size_t>));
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
    write_file_atomic(f, sbatch);
    std::string spec = array_spec(all);
    if (plan.slurm->max_running > 0) spec.append("%").append(std::to_string(plan.slurm->max_running));
    std::printf("ensemble: wrote %s (array %s)\n", f.string().c_str(), spec.c_str());
    if (!req.submit) {
      std::printf("submit it with: sbatch %s; then: millviz collect %s\n", f.string().c_str(), plan.dir.string().c_str());
      return kOk;
    }
    const std::string id = submit_sbatch(f);
    std::printf("slurm job %s submitted: %zu tasks, array %s; logs in %s/logs/; then: millviz collect %s\n", id.c_str(), all.size(),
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
