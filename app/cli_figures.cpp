// `millviz figures`: Figures 2-6 from one seed, or with bands over seeds (runs/figure_set.h).
#include <iostream>
#include <memory>

#include "cli.h"
#include "figure_set.h"
#include "run.h"

namespace millviz::cli {

void add_figures_command(CLI::App& app, Commands& out) {
  struct Flags {
    std::vector<std::string> which;
    std::string out, reading, ensemble;
    int threads = 1;
    bool no_progress = false;
    FiguresSeedsRequest seeds;
  };
  auto f = std::make_shared<Flags>();
  f->seeds.seeds = 1;
  f->reading = scenes_reading();
  auto* c = app.add_subcommand("figures", "the paper's Figures 2-6 with their data and a validation report");
  c->add_option("which", f->which, "figure numbers (2 3 4 5 6) or all (default all)");
  c->add_option("--out", f->out, "output folder (default out/figures)");
  c->add_option("--threads", f->threads, "worker threads")->check(CLI::Range(1, 256));
  add_gl_option(c);
  c->add_flag("--no-progress", f->no_progress, "no progress lines on stderr");
  c->add_option("--seeds", f->seeds.seeds, "with N > 1: Figures 3, 4(b), 5, 6 over seeds 1..N (median, 5-95 % band)")
      ->check(CLI::Range(1, 10000));
  c->add_option("--reading", f->reading, "with --seeds: design, literal or both (default: the embedded scenes', " + scenes_reading() + ")")
      ->check(CLI::IsMember({"design", "literal", "both"}));
  c->add_option("--jobs", f->seeds.jobs, "with --seeds: worker processes")->check(CLI::Range(1, 256));
  c->add_option("--ensemble", f->ensemble, "with --seeds: the ensemble folder to run or reuse (default out/ensemble)");
  out.push_back({c, [f, c] {
                   if (f->seeds.seeds > 1) {
                     FiguresSeedsRequest& s = f->seeds;
                     s.which = f->which, s.out = f->out, s.ensemble = f->ensemble, s.threads = f->threads;
                     s.progress = !f->no_progress, s.readings = readings_of(f->reading);
                     return figures_seeds_command(s);
                   }
                   if (c->count("--reading") > 0 || c->count("--jobs") > 0 || c->count("--ensemble") > 0) {
                     // the seed-1 figures use the embedded scenes as they are, with their reading: say so rather than ignore it
                     std::cerr << "millviz: figures: --reading, --jobs and --ensemble work with --seeds N (N > 1); the seed-1 "
                                  "figures use the embedded scenes' reading (" << scenes_reading() << ")\n";
                     return static_cast<int>(kBadInput);
                   }
                   return figures_command(f->which, f->out, f->threads, !f->no_progress);
                 }});
}

}  // namespace millviz::cli
