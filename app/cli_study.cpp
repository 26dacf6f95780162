// `millviz study FILE.toml`: which unstated assumption explains a difference from the paper (runs/study.h,
// docs/studies.md).
#include <memory>

#include "cli.h"
#include "study.h"

namespace millviz::cli {

void add_study_command(CLI::App& app, Commands& out) {
  struct Flags {
    StudyRequest req;
    std::string file, out, cache;
    bool no_progress = false, submit = false, slurm_flag = false;
    SlurmOptions sl;
  };
  auto f = std::make_shared<Flags>();
  auto* c = app.add_subcommand("study", "vary scene keys over ensembles and score the claims at each point against priors stated beforehand");
  c->add_option("file", f->file, "the study file (TOML; docs/studies.md)")->required();
  auto* jobs = c->add_option("--jobs", f->req.jobs, "worker processes (default 1)")->check(CLI::Range(1, 256));
  auto* threads = c->add_option("--threads", f->req.threads, "engine threads per worker")->check(CLI::Range(1, 256));
  c->add_option("--out", f->out, "study folder (default out/study/<file stem>); the same file resumes it");
  c->add_option("--cache", f->cache, "trajectory cache folder (default: the user's cache)");
  c->add_flag("--no-progress", f->no_progress, "no progress line on stderr");
  auto* slurm = c->add_flag("--slurm", f->slurm_flag, "write each point's plan and sbatch file (a Slurm array of its tasks) and run nothing; "
                                       "the same command without --slurm collects the points once their jobs ran");
  c->add_option("--partition", f->sl.partition, "with --slurm: the partition (default: the cluster's)")->needs(slurm);
  c->add_option("--time", f->sl.time, "with --slurm: wall-time limit of one task (Slurm format)")->needs(slurm);
  c->add_option("--cpus-per-task", f->sl.cpus_per_task, "with --slurm: CPUs of a task")->check(CLI::Range(1, 256))->needs(slurm);
  c->add_flag("--submit", f->submit, "with --slurm: submit each point's array with sbatch")->needs(slurm);
  slurm->excludes(jobs)->excludes(threads);
  out.push_back({c, [f] {
                   StudyRequest& r = f->req;
                   r.file = f->file, r.out = f->out, r.cache = f->cache, r.progress = !f->no_progress, r.submit = f->submit;
                   if (f->slurm_flag) r.slurm = f->sl;
                   return study_command(r);
                 }});
}

}  // namespace millviz::cli
