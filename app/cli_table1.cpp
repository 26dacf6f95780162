// `millviz table1`: the sixteen runs of Table 1 (runs/table1.h).
#include <memory>

#include "cli.h"
#include "table1.h"

namespace millviz::cli {

void add_table1_command(CLI::App& app, Commands& out) {
  struct Flags {
    Table1Request req;
    std::string out;
    bool no_progress = false;
  };
  auto f = std::make_shared<Flags>();
  auto* c = app.add_subcommand("table1", "all sixteen runs of Table 1 from three trajectories, with a summary");
  c->add_option("--threads", f->req.threads, "worker threads")->check(CLI::Range(1, 256));
  c->add_option("--out", f->out, "output folder (default out/; one folder per run)");
  c->add_flag("--no-cache", f->req.no_cache, "do not reuse cached trajectories from earlier commands");
  c->add_flag("--no-progress", f->no_progress, "no progress lines on stderr");
  c->add_option("--keys", f->req.keys_file,
                "a TOML file of scene keys applied to every run after its own (no base key), e.g. [contacts] "
                "reading = \"design\"; the runs' scenes are written to OUT/table1-scenes/");
  out.push_back({c, [f] {
                   f->req.out = f->out;
                   f->req.progress = !f->no_progress;
                   return table1_command(f->req);
                 }});
}

}  // namespace millviz::cli
