// `millviz ensemble`, `millviz task` and `millviz collect`: seeds of each run, locally or as a plan of
// tasks (for a Slurm array), and merging a plan's tasks (runs/ensemble.h, docs/clusters.md).
#include <memory>

#include "cli.h"
#include "ensemble.h"

namespace millviz::cli {

namespace {
struct EnsembleFlags {
  EnsembleRequest req;
  std::string reading, out, plan, slurm, cache;
  bool no_progress = false;
  SlurmOptions sl;
};

// The --slurm options, each only with --slurm.
void add_slurm_options(CLI::App* c, EnsembleFlags& f, CLI::Option* slurm) {
  c->add_option("--partition", f.sl.partition, "with --slurm: the partition (default: the cluster's)")->needs(slurm);
  c->add_option("--time", f.sl.time, "with --slurm: wall-time limit of one task (Slurm format, e.g. 2:00:00)")->needs(slurm);
  c->add_option("--cpus-per-task", f.sl.cpus_per_task, "with --slurm: CPUs of a task, its engine threads (default 1)")
      ->check(CLI::Range(1, 256))
      ->needs(slurm);
  c->add_option("--max-running", f.sl.max_running, "with --slurm: at most M tasks at once (the array's %M)")
      ->check(CLI::Range(1, 100000))
      ->needs(slurm);
  c->add_flag("--submit", f.req.submit, "with --slurm: submit it with sbatch and print the job id")->needs(slurm);
}

void add_ensemble(CLI::App& app, Commands& out) {
  auto f = std::make_shared<EnsembleFlags>();
  EnsembleRequest& e = f->req;
  f->reading = scenes_reading();
  auto* c = app.add_subcommand("ensemble", "seeds of each run: per-seed results and summaries over the seeds");
  c->add_option("scenes", e.scenes, "scene names or paths, or table1 (runs 1-16)")->required();
  c->add_option("--seeds", e.seeds, "seeds 1..N of each run (default 8)")->check(CLI::Range(1, 10000));
  c->add_option("--reading", f->reading, "contact reading of every member: design, literal or both (default: the embedded scenes', " +
                                            scenes_reading() + ")")
      ->check(CLI::IsMember({"design", "literal", "both"}));
  auto* jobs = c->add_option("--jobs", e.jobs, "worker processes (default 1)")->check(CLI::Range(1, 256));
  auto* threads = c->add_option("--threads", e.threads, "engine threads per worker")->check(CLI::Range(1, 256));
  auto* out_opt = c->add_option("--out", f->out, "output folder (default out/ensemble)");
  c->add_flag("--keep-logs", e.keep_logs, "keep each trajectory in the cache after all its runs are written");
  c->add_flag("--no-progress", f->no_progress, "no progress line on stderr");
  auto* plan = c->add_option("--plan", f->plan, "write the plan DIR/plan.json (DIR: the ensemble folder) and run nothing");
  auto* slurm = c->add_option("--slurm", f->slurm, "write the plan and DIR/sweep.sbatch, a Slurm array job of its tasks");
  c->add_option("--cache", f->cache, "trajectory cache folder (default: the user's cache; with --plan/--slurm DIR/cache)");
  c->add_option("--checkpoint-every", e.checkpoint_every_s, "wall seconds between checkpoints of a trajectory (default 60; 0: every 0.02 s simulated)")
      ->check(CLI::Range(0.0, 1e6));
  add_slurm_options(c, *f, slurm);
  plan->excludes(slurm)->excludes(out_opt)->excludes(jobs);
  slurm->excludes(out_opt)->excludes(jobs)->excludes(threads);
  out.push_back({c, [f] {
                   EnsembleRequest& r = f->req;
                   r.readings = readings_of(f->reading), r.out = f->out, r.progress = !f->no_progress, r.cache = f->cache;
                   if (!f->plan.empty() || !f->slurm.empty()) r.plan_only = true, r.out = f->plan.empty() ? f->slurm : f->plan;
                   if (!f->slurm.empty()) r.slurm = f->sl;
                   return ensemble_command(r);
                 }});
}

void add_task(CLI::App& app, Commands& out) {
  struct Flags {
    std::string dir;
    int index = -1, threads = 0;
  };
  auto f = std::make_shared<Flags>();
  auto* c = app.add_subcommand("task", "run one task of a plan (millviz ensemble --plan/--slurm) into DIR/tasks/<index>/");
  c->add_option("dir", f->dir, "the plan's folder (holds plan.json)")->required();
  c->add_option("index", f->index, "task index, 0 <= index < number of tasks")->required();
  c->add_option("--threads", f->threads, "engine threads (default: the plan's)")->check(CLI::Range(1, 256));
  out.push_back({c, [f] { return task_command(f->dir, f->index, f->threads); }});
}

void add_collect(CLI::App& app, Commands& out) {
  struct Flags {
    std::string dir, partition, time;
    bool resubmit = false, submit = false;
    int cpus = 0, max = 0;
  };
  auto f = std::make_shared<Flags>();
  auto* c = app.add_subcommand("collect", "merge a plan's finished tasks into the ensemble's outputs; name the missing ones");
  c->add_option("dir", f->dir, "the plan's folder (holds plan.json)")->required();
  auto* re = c->add_flag("--resubmit", f->resubmit, "write DIR/resubmit.sbatch, an array of only the missing tasks");
  c->add_flag("--submit", f->submit, "with --resubmit: submit it with sbatch and print the job id")->needs(re);
  auto* part = c->add_option("--partition", f->partition, "with --resubmit: the partition (default: the plan's)")->needs(re);
  auto* time = c->add_option("--time", f->time, "with --resubmit: wall-time limit of one task (default: the plan's)")->needs(re);
  auto* cpus = c->add_option("--cpus-per-task", f->cpus, "with --resubmit: CPUs (threads) of a task (default: the plan's)")
                   ->check(CLI::Range(1, 256))
                   ->needs(re);
  auto* max = c->add_option("--max-running", f->max, "with --resubmit: at most M tasks at once (default: the plan's)")
                  ->check(CLI::Range(1, 100000))
                  ->needs(re);
  out.push_back({c, [f, part, time, cpus, max] {
                   SlurmOverrides over;
                   if (part->count()) over.partition = f->partition;
                   if (time->count()) over.time = f->time;
                   if (cpus->count()) over.cpus_per_task = f->cpus;
                   if (max->count()) over.max_running = f->max;
                   return collect_command(f->dir, f->resubmit, f->submit, over);
                 }});
}
}  // namespace

void add_ensemble_commands(CLI::App& app, Commands& out) {
  add_ensemble(app, out);
  add_task(app, out);
  add_collect(app, out);
}

}  // namespace millviz::cli
