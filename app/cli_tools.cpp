// The commands around the runs: `convergence`, `check`, `list`, `bench`, `report`, `cache list|clean`.
#include <memory>

#include "cache.h"
#include "check.h"
#include "compare.h"
#include "cli.h"
#include "report.h"
#include "studies.h"

namespace millviz::cli {

namespace {
void add_convergence(CLI::App& app, Commands& out) {
  auto f = std::make_shared<ConvergenceRequest>();
  auto* c = app.add_subcommand("convergence", "error against wall time over time steps and wall schemes");
  c->add_option("scene", f->scene, "scene name or path")->required();
  c->add_option("--dt", f->dts, "time steps [s] (default 20e-6 down to 0.3125e-6, halving)")->check(CLI::Range(1e-9, 1e-4));
  c->add_option("--schemes", f->schemes, "wall schemes: explicit, exact (default both)");
  c->add_option("--t-end", f->h_long, "long horizon after the branch point [s] (impact statistics, alpha_cum)")->check(CLI::Range(1e-4, 10.0));
  c->add_option("--t-short", f->h_short, "trajectory-error horizon after the branch point [s]")->check(CLI::Range(1e-5, 1.0));
  c->add_option("--threads", f->threads, "worker threads")->check(CLI::Range(1, 256));
  c->add_option("--out", f->out, "output folder (default out/convergence/<scene>)");
  out.push_back({c, [f] { return convergence_command(*f); }});
}

void add_check_list(CLI::App& app, Commands& out) {
  struct ListFlags {
    bool keys = false, markdown = false;
  };
  auto lf = std::make_shared<ListFlags>();
  auto* l = app.add_subcommand("list", "list the embedded scenes with their Table 1 values, or every scene key");
  auto* keys = l->add_flag("--keys", lf->keys, "every scene key: section, type, unit, accepted values, default, effect");
  l->add_flag("--markdown", lf->markdown, "with --keys: as docs/scenes.md (Markdown)")->needs(keys);
  out.push_back({l, [lf] { return lf->keys ? list_keys_command(lf->markdown) : list_command(); }});
  struct Flags {
    std::string scene;
    double dt = -1;
  };
  auto f = std::make_shared<Flags>();
  auto* c = app.add_subcommand("check", "print per contact class the stability and accuracy figures");
  c->add_option("scene", f->scene, "scene name or path")->required();
  c->add_option("--dt", f->dt, "time step [s] to analyse instead of the scene's")->check(CLI::Range(1e-12, 1e-3));
  out.push_back({c, [f] { return check_command(f->scene, f->dt); }});
}

void add_bench(CLI::App& app, Commands& out) {
  auto f = std::make_shared<BenchRequest>();
  auto* c = app.add_subcommand("bench", "particle-steps per second on the paper scene after relaxation");
  c->add_option("--scene", f->scene, "scene to time (default run01, the paper scene)");
  c->add_option("--threads", f->threads, "worker threads")->check(CLI::Range(1, 256));
  c->add_option("--reading", f->reading, "contact assignment (default: the scene's own)")->check(CLI::IsMember({"design", "literal"}));
  c->add_option("--steps", f->steps, "timed steps per repetition")->check(CLI::Range(1L, 100000000L));
  c->add_option("--particles", f->particles, "N particles in the same vial (initial array packed to fit; same particle size), to show cost O(N)")
      ->check(CLI::Range(1, 200000));
  c->add_option("--vial", f->vial,
                "with --particles: same (the scene's vial, a denser powder) or scaled (every length times "
                "(N/N0)^(1/3): the same powder density)")
      ->check(CLI::IsMember({"same", "scaled"}));
  c->add_option("--reps", f->reps, "repetitions (the median is reported)")->check(CLI::Range(1, 101));
  c->add_option("--mode", f->mode,
                "step: DEM throughput; proximity: with the proximity log recorded (its overhead); "
                "proximity-thread: the log recorded on its own thread beside the engine (its wall-clock overhead "
                "given a second core); replay: the scene's reaction replayed on its cached trajectory (run the scene first)")
      ->check(CLI::IsMember({"step", "proximity", "proximity-thread", "replay"}));
  c->add_option("--trajectory", f->trajectory_file, "replay mode: trajectory file to replay on (default: the scene's cache entry)");
  out.push_back({c, [f] { return bench_command(*f); }});
}

void add_compare(CLI::App& app, Commands& out) {
  struct Flags {
    std::string a, b, out;
    double alpha = 0.05;
  };
  auto f = std::make_shared<Flags>();
  auto* c = app.add_subcommand("compare", "whether two ensembles differ beyond the seeds' spread (Mann-Whitney, Holm); exit 1 if any quantity does");
  c->add_option("a", f->a, "the first ensemble folder (ensemble_runs.csv, claims.json)")->required();
  c->add_option("b", f->b, "the second ensemble folder")->required();
  c->add_option("--out", f->out, "also write compare.md and compare.csv into this folder");
  c->add_option("--alpha", f->alpha, "family-wise error rate of Holm's procedure (default 0.05)")->check(CLI::Range(1e-6, 0.5));
  out.push_back({c, [f] { return compare_command(CompareRequest{f->a, f->b, f->out, f->alpha}); }});
}

void add_report_cache(CLI::App& app, Commands& out) {
  auto report_out = std::make_shared<std::string>();
  auto* r = app.add_subcommand("report", "an HTML page over the outputs folder: DIR/report/index.html (offline)");
  r->add_option("--out", *report_out, "the outputs folder of table1, figures, ensemble and run01 (default out)");
  out.push_back({r, [report_out] { return report_command(*report_out); }});
  auto* cache = app.add_subcommand("cache", "what the trajectory cache holds, and cleaning it (safe while other millviz processes run)");
  cache->require_subcommand(1);
  auto* list = cache->add_subcommand("list", "every cached trajectory: scene, seed, reading, simulated time, size, last use");
  out.push_back({list, [] { return cache_list_command(); }});
  struct Flags {
    double days = -1;
    bool all = false;
  };
  auto f = std::make_shared<Flags>();
  auto* clean = cache->add_subcommand("clean", "remove cached trajectories (those another process uses are kept)");
  auto* days = clean->add_option("--older-than", f->days, "remove those not used for DAYS days")->check(CLI::Range(0.0, 1e5));
  clean->add_flag("--all", f->all, "remove every trajectory")->excludes(days);
  out.push_back({clean, [f] { return cache_clean_command(f->days, f->all); }});
}
}  // namespace

void add_tool_commands(CLI::App& app, Commands& out) {
  add_convergence(app, out);
  add_check_list(app, out);
  add_bench(app, out);
  add_compare(app, out);
  add_report_cache(app, out);
}

}  // namespace millviz::cli
