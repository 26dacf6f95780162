// A batch of runs (Table 1, the figures' runs, an ensemble's members, a study's points) grouped by the
// trajectory they share, and where the groups run (`Executor`: threads of this process, forked worker
// processes, a Slurm array). Each group's runs are computed by one thread in one order, so the outputs do
// not depend on the executor or on the number of lanes; only the wall time does (docs/speed.md).
#pragma once

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "scene.h"

namespace millviz {

// The runs of one trajectory (one mechanical input hash): their indices in the batch, slowest reaction
// (smallest k) first so that the later ones only replay on it, every d_ig of them (the proximity log's
// thresholds, ascending, unique) and the longest horizon.
struct TrajectoryGroup {
  std::string mechanical_input_hash;
  std::vector<std::size_t> runs;     // indices into the batch's scenes
  std::vector<double> thresholds_m;  // [m] d_ig of the runs with the reaction on
  double horizon_s = 0;              // [s] the longest [reaction] max_time_s (or [integration] t_end_s)
};

// [s] a scene's horizon: [reaction] max_time_s, or [integration] t_end_s without the reaction.
double horizon_of(const Scene& s);

// The groups of `scenes`, in the order their first run appears; within a group the runs' order is
// `scenes`' order, stably sorted by rate constant.
std::vector<TrajectoryGroup> group_by_trajectory(const std::vector<Scene>& scenes);

// A batch: scene arguments (embedded names or paths) with their scenes, ordered so that each
// trajectory's runs are together, slowest reaction first (by frequency, then rate constant, stably), and
// their trajectory groups.
struct Batch {
  std::vector<std::string> args;
  std::vector<Scene> scenes;
  std::vector<TrajectoryGroup> groups;
};
// Loads every scene (a bad one throws SceneError naming its file) and orders and groups them.
Batch make_batch(const std::vector<std::string>& args);

// [s] an estimate of a group's work for ordering jobs: its horizon times its runs (a run that only
// replays costs far less than the trajectory, but more runs mean more outputs and a longer horizon).
double group_cost(const TrajectoryGroup& g);

class TrajectoryStore;
// Estimated wall time [s] of each of the batch's runs, by index (estimated_run_cost_s, progress.h): a
// group's first run simulates from what `store` holds to the group's latest expected end; the others replay.
std::vector<double> batch_run_costs(const Batch& b, const TrajectoryStore& store, int threads);

// Where a batch's jobs (one per group) run. A job is a function of its index and the lane it runs on; the
// lane tells a job whether it owns the command's progress line and a spare core for its proximity log.
struct Lane {
  int index = 0;      // 0: the calling thread or the first worker
  bool main = true;   // the lane that prints the command's progress
};
using JobFn = std::function<int(std::size_t job, const Lane& lane)>;

class Executor {
 public:
  virtual ~Executor() = default;
  // Runs job(i, lane) for every i in [0, costs.size()) (costs: an estimate of each job's work, for the
  // order) and returns the worst exit status (0: all succeeded). An exception of a job is rethrown after
  // the other lanes have stopped.
  virtual int run(const std::vector<double>& costs, const JobFn& job) = 0;
};

// Threads of this process. One lane: every job in turn on the calling thread. Two lanes (one engine
// thread on a machine with a core to spare): the costliest job on the calling thread (the main lane), the
// others one after another on a second thread at a lower priority (nice +3, measured best of 0, +3 and
// +10; docs/speed.md), which use what the first leaves of the cores.
// `on_wait(n)` is called when the main lane has finished and n jobs still run beside it (progress).
class ThreadExecutor final : public Executor {
 public:
  // on_wait(jobs beside, done): called on the calling thread when its jobs are done and the other lane's
  // are not; `done` turns true when the other lane has stopped (finished or failed).
  using WaitFn = std::function<void(std::size_t, const std::atomic<bool>&)>;
  explicit ThreadExecutor(int lanes, WaitFn on_wait = {})
      : lanes_(lanes < 2 ? 1 : 2), on_wait_(std::move(on_wait)) {}
  int run(const std::vector<double>& costs, const JobFn& job) override;
  int lanes() const { return lanes_; }
  // The jobs the calling thread runs for these costs (the others run beside it).
  std::vector<std::size_t> main_jobs(const std::vector<double>& costs) const;

 private:
  int lanes_;
  WaitFn on_wait_;
};

// Forked worker processes sharing one queue of the jobs, the costliest first, so that the last job to
// finish is a short one and no worker sits idle while another still has jobs waiting. `poll` is called
// about once a second while the workers run (the ensemble's progress line). Jobs report through files
// only (a job runs in a child process).
class ProcessExecutor final : public Executor {
 public:
  explicit ProcessExecutor(int workers, std::function<void()> poll = {}) : workers_(workers), poll_(std::move(poll)) {}
  int run(const std::vector<double>& costs, const JobFn& job) override;

 private:
  int workers_;
  std::function<void()> poll_;
};

// A Slurm array over the jobs: `run` writes the sbatch file `file` (its text from `sbatch_for`, given the
// job indices) and, with `submit`, submits it; the jobs themselves run later on the cluster's nodes as
// `millviz task DIR <index>`. `job_id()` is the submitted job's id (empty without `submit`).
class SlurmExecutor final : public Executor {
 public:
  SlurmExecutor(std::filesystem::path file, std::function<std::string(const std::vector<int>&)> sbatch_for, bool submit)
      : file_(std::move(file)), sbatch_for_(std::move(sbatch_for)), submit_(submit) {}
  int run(const std::vector<double>& costs, const JobFn& job) override;
  const std::string& job_id() const { return job_id_; }

 private:
  std::filesystem::path file_;
  std::function<std::string(const std::vector<int>&)> sbatch_for_;
  bool submit_;
  std::string job_id_;
};

}  // namespace millviz
