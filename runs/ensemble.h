// `millviz ensemble` (docs/clusters.md): seeds of each run, their per-seed results, and summaries over
// the seeds (median and the 2.5-97.5 % percentile interval). An ensemble is a plan (docs/clusters.md "On a
// cluster"): one task per trajectory, written to DIR/plan.json, run by `millviz task DIR <index>` (on this
// machine by worker processes, or on a cluster as a Slurm array job), and merged by `millviz collect DIR`.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "claims.h"
#include "scene.h"

namespace millviz {

// How a plan's tasks go to Slurm (docs/clusters.md "On a cluster"). Nothing else of a site goes into the sbatch file.
struct SlurmOptions {
  std::string partition;  // empty: the cluster's default partition
  std::string time;       // wall-time limit of one task in Slurm's format ("30", "2:00:00", "1-12"); empty: the partition's
  int cpus_per_task = 1;  // CPUs of one task, also its `millviz task --threads`
  int max_running = 0;    // at most this many tasks at once (the array's %M); 0: no limit of its own
};

struct EnsembleRequest {
  std::vector<std::string> scenes;  // names, paths, or "table1" (runs 1-16)
  int seeds = 8;                    // seeds 1..seeds
  std::vector<std::string> readings = {"design"};  // the default scenes' reading
  int jobs = 1;                     // worker processes
  int threads = 1;                  // engine threads per worker
  std::filesystem::path out;        // default out/ensemble
  bool keep_logs = false;           // keep each trajectory in the cache after all its runs are written
  bool progress = true;
  std::filesystem::path cache;      // trajectory cache; empty: TrajectoryStore::default_dir(), or DIR/cache for a plan only
  double checkpoint_every_s = 60;   // [s] wall time between checkpoints of a trajectory (0: after every chunk)
  bool plan_only = false;           // --plan/--slurm: write the plan into `out` and run nothing
  std::optional<SlurmOptions> slurm;  // --slurm: also write out/sweep.sbatch
  bool submit = false;              // --submit: sbatch it and print the job id
  SceneText keys;                   // keys laid over every member's scene (a study point's); empty text: none
};
int ensemble_command(const EnsembleRequest& req);

// One finished member of an ensemble: its run folder.
struct EnsembleMember {
  std::string run, reading;
  int seed = 1;
  std::filesystem::path dir;
};

// What one member's run folder gives.
struct EnsembleRow {
  std::string run, reading, end_reason;
  int seed = 1;
  double nu_hz = 0, k_per_s = 0, d_ig_m = 0, alpha_min = 0, period_s = 0, avrami_n = 0;
  double t01_s, t05_s, t09_s;        // [s] NaN: not reached
  double alpha_cum_final = 0;
  int ignited = 0, first_candidates = 0;
  double t_first_s;                  // [s] NaN: never ignited
  double simulated_s = 0;            // [s]
  RunRecord record;                  // what the claims (validation/claims.h) read of the run folder
};

// ---- The plan (runs/ensemble_plan.cpp) ----

// One run of the ensemble: a Table 1 run (or any scene) with a seed and a reading.
struct PlanMember {
  std::string run, reading;
  int seed = 1;
  std::filesystem::path scene_file, out;  // its variant scene and its run folder (plan.json: relative to DIR)
  std::string scene_text;                 // the variant scene: base run, [integration] seed, [contacts] reading
  std::string input_hash;                 // full_input_hash of the scene when planned
  double horizon_s = 0;                   // [s] [reaction] max_time_s, or [integration] t_end_s without the reaction
  Scene scene;                            // loaded by load_plan (with_scenes)
};
// One task: the members sharing one trajectory, slowest reaction (smallest k) first, so that the others
// only replay; every d_ig of the members is recorded in its proximity log.
struct PlanTask {
  int index = 0;
  std::string reading, mechanical_input_hash;
  int seed = 1;
  double nu_hz = 0;                   // [Hz]
  double horizon_s = 0;               // [s] the longest horizon of its members
  std::vector<double> thresholds_m;   // [m] proximity thresholds of its trajectory
  std::vector<PlanMember> members;
  std::string digest;                 // SHA-256 of its entry in plan.json: a result is taken only for this entry
};
struct EnsemblePlan {
  std::filesystem::path dir;          // the ensemble folder (holds plan.json), as given
  std::string cache_text;             // plan.json "cache": absolute, or relative to DIR
  std::filesystem::path cache;        // the cache folder resolved against DIR
  int threads = 1;                    // engine threads of a task (millviz task --threads overrides it)
  bool keep_logs = false;
  double checkpoint_every_s = 60;     // [s]
  int seeds = 1;
  std::vector<std::string> scenes, readings;
  std::optional<SlurmOptions> slurm;  // the options of --slurm (collect --resubmit uses them)
  std::vector<PlanTask> tasks;
};
// The runs of scene arguments: "table1" as the embedded runs 1-16, sorted, each once.
std::vector<std::string> expand_scene_args(const std::vector<std::string>& scenes);
// How a variant scene names the run it lays keys over: the embedded name, or the run file's absolute path.
std::string base_reference(const Scene& base, const std::string& run_arg);
// The plan of a request, in memory; checks every input (scenes, ranges, the Slurm options) and writes nothing.
EnsemblePlan make_plan(const EnsembleRequest& req);
// Writes the members' scene files, DIR/logs/ (Slurm), then DIR/plan.json, each file atomically and only
// when its contents change.
void write_plan(const EnsemblePlan& plan);
// Reads DIR/plan.json; with_scenes: loads every member's scene and checks that its inputs are those
// planned. Throws SceneError (bad input) naming the file and the field.
EnsemblePlan load_plan(const std::filesystem::path& dir, bool with_scenes);
// Loads the scenes of one task (and checks their input hashes).
void load_task_scenes(const EnsemblePlan& plan, PlanTask& task);

// Runs task `index` (docs/clusters.md "On a cluster"): its members' run folders under DIR/runs/, each finished one
// kept (a manifest marks it), the trajectory resumed from its checkpoint in the plan's cache; then
// DIR/tasks/<index>/done.json, written last. A failure writes DIR/tasks/<index>/failed.json (status and
// message) instead. Returns the task's exit status; verbose: lines on stderr for a log.
// `log_thread`: record the proximity log on a thread of its own (when a core is spare for it).
int run_task(const EnsemblePlan& plan, int index, int threads, bool verbose, bool log_thread = false);
// `millviz task DIR <index> [--threads N]`.
int task_command(const std::filesystem::path& dir, int index, int threads);

// Whether each task is finished, and why not.
struct TaskState {
  int index = 0;
  bool done = false;
  int status = 0;      // recorded exit status of a finished task
  std::string reason;  // why it is not done: its failure, the last lines of its log, or that it has no result
  std::string build;   // millviz version and git revision that ran a finished task
};
std::vector<TaskState> task_states(const EnsemblePlan& plan);
// Merges the finished tasks into ensemble_runs.csv, ensemble_summary.csv, ensemble_pooled.csv and
// ensemble.md of DIR (exactly the local ensemble's outputs); with a task missing, writes nothing and
// lists them. Requires the plan's scenes (load_plan with_scenes).
struct Collected {
  bool complete = false;
  int status = 0;  // worst recorded status of the tasks
  std::vector<TaskState> missing;
  std::vector<EnsembleMember> members;
  std::vector<EnsembleRow> rows;  // what each member's run folder gives, in the members' order
};
Collected collect_plan(const EnsemblePlan& plan);
// Flags of `collect --resubmit` that replace the plan's Slurm options.
struct SlurmOverrides {
  std::optional<std::string> partition, time;
  std::optional<int> cpus_per_task, max_running;
};
// `millviz collect DIR [--resubmit [--submit]]`: exit 0 (or the worst status of a task) when every task is
// done and the outputs are written; 1 when a task is missing (with --resubmit after writing, and with
// --submit submitting, DIR/resubmit.sbatch of only those).
int collect_command(const std::filesystem::path& dir, bool resubmit, bool submit, const SlurmOverrides& over);

// ---- Slurm (runs/slurm.cpp) ----

// Checks the options (partition and time syntax, ranges); throws SceneError naming the flag and value.
void check_slurm_options(const SlurmOptions& o);
// The sbatch file of an array over `indices` of the plan: one array index per task, logs in
// DIR/logs/task-<index>.log (appended by each attempt), `millviz task` with --threads = cpus-per-task.
std::string sbatch_text(const EnsemblePlan& plan, const SlurmOptions& o, const std::vector<int>& indices);
// "0-3,7,9-10": the array's index list.
std::string array_spec(const std::vector<int>& indices);
// Runs `sbatch --parsable file`; returns the job id. Throws std::runtime_error with sbatch's output.
std::string submit_sbatch(const std::filesystem::path& file);

// ---- The statistics (runs/ensemble_stats.cpp) ----

struct EnsembleResult {
  int status = 0;  // worst exit status of the workers
  std::vector<EnsembleMember> members;
  std::vector<EnsembleRow> rows;  // what each member's run folder gives, in the members' order
};
// Runs (or resumes) the ensemble and writes its CSVs; what ensemble_command and `figures --seeds` use.
EnsembleResult run_ensemble(const EnsembleRequest& req);

EnsembleRow read_member(const Scene& scene, const std::string& run, const std::string& reading, int seed, const std::filesystem::path& dir);
// The claims rows (validation/claims.h) of the members.
std::vector<ClaimRow> ensemble_claims(const std::vector<EnsembleRow>& rows);
// ensemble_runs.csv (one row per seed and run), ensemble_summary.csv (per reading and run),
// ensemble_pooled.csv (per reading and frequency, pooled over seeds), ensemble.md (with the claims and the
// typical seed of each reading), claims.json.
void write_ensemble_outputs(const std::vector<EnsembleRow>& rows, const std::filesystem::path& out);

}  // namespace millviz
