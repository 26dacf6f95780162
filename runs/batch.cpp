// Batches grouped by trajectory, and the executors that run their jobs (runs/batch.h).
#include "batch.h"

#include "progress.h"
#include "trajectory_store.h"

#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <map>
#include <new>
#include <numeric>
#include <stdexcept>
#include <thread>

#if defined(MILLVIZ_SANITIZE)
#include <sanitizer/lsan_interface.h>  // workers end with _exit, which skips LeakSanitizer's check at exit
#endif

#include "run.h"

namespace millviz {

double horizon_of(const Scene& s) { return s.reaction_enabled ? s.max_time_s : s.t_end_s; }  // [s]

std::vector<TrajectoryGroup> group_by_trajectory(const std::vector<Scene>& scenes) {
  std::vector<TrajectoryGroup> groups;
  std::map<std::string, std::size_t> at;  // mechanical input hash -> its group
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    const std::string h = mechanical_input_hash(scenes[k]);
    auto [it, added] = at.emplace(h, groups.size());
    if (added) groups.push_back(TrajectoryGroup{h, {}, {}, 0});
    TrajectoryGroup& g = groups[it->second];
    g.runs.push_back(k);
    if (scenes[k].reaction_enabled) g.thresholds_m.push_back(scenes[k].ignition_gap_m);
    g.horizon_s = std::max(g.horizon_s, horizon_of(scenes[k]));
  }
  for (auto& g : groups) {
    std::stable_sort(g.runs.begin(), g.runs.end(), [&](std::size_t a, std::size_t b) {
      return scenes[a].rate_constant_per_s < scenes[b].rate_constant_per_s;  // slowest reaction first
    });
    std::sort(g.thresholds_m.begin(), g.thresholds_m.end());
    g.thresholds_m.erase(std::unique(g.thresholds_m.begin(), g.thresholds_m.end()), g.thresholds_m.end());
  }
  return groups;
}

Batch make_batch(const std::vector<std::string>& args) {
  std::vector<std::pair<std::string, Scene>> runs;
  for (const auto& a : args) runs.emplace_back(a, load_scene(a));
  std::stable_sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) {
    if (a.second.frequency_hz != b.second.frequency_hz) return a.second.frequency_hz < b.second.frequency_hz;
    return a.second.rate_constant_per_s < b.second.rate_constant_per_s;
  });
  Batch b;
  for (auto& [a, s] : runs) b.args.push_back(a), b.scenes.push_back(std::move(s));
  b.groups = group_by_trajectory(b.scenes);
  return b;
}

std::vector<double> batch_run_costs(const Batch& b, const TrajectoryStore& store, int threads) {
  std::vector<double> c(b.scenes.size(), 0);
  for (const auto& g : b.groups) {
    double end = 0;
    for (std::size_t k : g.runs) end = std::max(end, expected_end_s(b.scenes[k]));
    bool first = true;
    for (std::size_t k : g.runs) {  // the first run simulates the trajectory; the others replay on it
      const Scene& s = b.scenes[k];
      c[k] = first ? estimated_run_cost_s(s, store.cached_seconds(s), end, threads) : estimated_run_cost_s(s, 0, 0, threads);
      first = false;
    }
  }
  return c;
}

double group_cost(const TrajectoryGroup& g) { return g.horizon_s * static_cast<double>(g.runs.size()); }

std::vector<std::size_t> ThreadExecutor::main_jobs(const std::vector<double>& costs) const {
  if (lanes_ > 1 && costs.size() > 1)  // the costliest job (the first of equal ones) here, the others beside it
    return {static_cast<std::size_t>(std::max_element(costs.begin(), costs.end()) - costs.begin())};
  std::vector<std::size_t> all(costs.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  return all;
}

int ThreadExecutor::run(const std::vector<double>& costs, const JobFn& job) {
  const std::vector<std::size_t> mine = main_jobs(costs);
  std::vector<std::size_t> beside;
  for (std::size_t k = 0; k < costs.size(); ++k)
    if (std::find(mine.begin(), mine.end(), k) == mine.end()) beside.push_back(k);
  int worst = kOk;
  std::exception_ptr beside_failure;
  std::thread other;
  std::atomic<bool> beside_done{false};
  if (!beside.empty())
    other = std::thread([&] {
      // this thread only (Linux: nice is per thread; a refusal leaves it at the default)
      setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 3);
      try {
        for (std::size_t k : beside) {
          const int c = job(k, Lane{1, false});
          if (c != kOk) worst = c;  // read after join
        }
      } catch (...) {
        beside_failure = std::current_exception();
      }
      beside_done = true;
    });
  int here = kOk;
  try {
    for (std::size_t k : mine) {
      const int c = job(k, Lane{0, true});
      if (c != kOk) here = c;
    }
  } catch (...) {
    if (other.joinable()) other.join();
    throw;
  }
  if (other.joinable()) {
    if (on_wait_) on_wait_(beside.size(), beside_done);
    other.join();
  }
  if (beside_failure) std::rethrow_exception(beside_failure);
  return here != kOk ? here : worst;
}

int ProcessExecutor::run(const std::vector<double>& costs, const JobFn& job) {
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  // the queue's head: an atomic counter in memory shared with the forked workers
  void* shm = mmap(nullptr, sizeof(std::atomic<std::size_t>), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shm == MAP_FAILED) throw std::runtime_error("cannot map the workers' shared job counter");
  static_assert(std::atomic<std::size_t>::is_always_lock_free, "the shared job counter must be lock-free across processes");
  auto* next = new (shm) std::atomic<std::size_t>(0);
  std::vector<pid_t> kids;
  for (int w = 0; w < workers_; ++w) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("cannot start a worker process");
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);  // a killed command takes its workers with it
      int code = kOk;
      try {
        for (std::size_t k = next->fetch_add(1); k < order.size(); k = next->fetch_add(1)) {
          const int c = job(order[k], Lane{w, w == 0});
          if (c != kOk) code = c;
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "millviz: worker %d: %s\n", w, e.what()), code = kRuntimeFailure;
      }
      std::fflush(nullptr);
#if defined(MILLVIZ_SANITIZE)
      if (__lsan_do_recoverable_leak_check() != 0 && code == kOk) code = kRuntimeFailure;  // a leak fails the worker
#endif
      _exit(code);
    }
    kids.push_back(pid);
  }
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
    if (poll_) poll_();
    if (running > 0) sleep(1);
  }
  munmap(shm, sizeof(std::atomic<std::size_t>));
  return worst;
}

}  // namespace millviz
