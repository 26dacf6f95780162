// `millviz figures` (runs/figure_set.h): the runs the requested figures name (one seed, a dying run
// drawn with the first seed that spreads), the figures, index.md, validate.md and claims.json; with
// --seeds, the Table 1 ensemble and the figures with bands over its seeds.
#include "figure_set.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "batch.h"
#include "claims.h"
#include "ensemble.h"
#include "figures.h"
#include "git_revision.h"
#include "io.h"
#include "pipeline.h"
#include "progress.h"
#include "run.h"
#include "run_folder.h"
#include "trajectory_store.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {
std::set<int> parse_figures(const std::vector<std::string>& which) {
  std::set<int> want;
  for (const auto& w : which) {
    if (w == "all") {
      for (const auto& r : figure_recipes()) want.insert(r.number);
      continue;
    }
    int n = 0;
    try {
      n = std::stoi(w);
    } catch (...) {
    }
    if (n < 2 || n > 6 || std::to_string(n) != w)
      throw SceneError("figure '" + w + "' does not exist; accepted: 2, 3, 4, 5, 6 or all");
    want.insert(n);
  }
  if (want.empty())
    for (const auto& r : figure_recipes()) want.insert(r.number);
  return want;
}
}  // namespace

int figures_seeds_command(const FiguresSeedsRequest& req) {
  const std::set<int> want = parse_figures(req.which);
  const fs::path out = req.out.empty() ? fs::path("out") / "figures" : req.out;
  ensure_writable_dir(out);
  // the whole Table 1 ensemble, not only the figures' runs: its ensemble.md, shared with `millviz ensemble
  // table1`, and validate.md then score every claim (the other runs share the figures' trajectories)
  EnsembleRequest e;
  e.scenes = {"table1"};
  if (!want.count(3) && !want.count(4) && !want.count(5) && !want.count(6))
    throw SceneError("figure 2 has no seed bands; ask for 3, 4, 5, 6 or all with --seeds");
  e.seeds = req.seeds, e.readings = req.readings, e.jobs = req.jobs, e.threads = req.threads;
  e.progress = req.progress;
  e.out = req.ensemble.empty() ? fs::path("out") / "ensemble" : req.ensemble;
  const auto t0 = Clock::now();
  const EnsembleResult res = run_ensemble(e);
  CommandProgress cp("figures", req.readings.size() * (want.size() - want.count(2)), req.progress);
  for (const auto& reading : req.readings) {
    std::map<std::string, std::vector<RunData>> runs;
    for (const auto& m : res.members)
      if (m.reading == reading) runs[m.run].push_back(load_run(m.run, m.dir));
    const fs::path dir = out / ("seeds-" + reading);
    ensure_writable_dir(dir);
    std::ostringstream idx;
    idx << "# millviz figures over " << req.seeds << " seeds, " << reading << " reading\n\nmillviz " MILLVIZ_VERSION " ("
        MILLVIZ_GIT_REVISION "). Line: median over the seeds; band: 5-95 % of the seeds. Runs: " << e.out.string() << "/runs/"
        << reading << "/.\n\n";
    for (int n : want) {
      if (n == 2) continue;
      cp.start("figure " + std::to_string(n), "over " + std::to_string(req.seeds) + " seeds (" + reading + ")");
      const FigureOutput o = make_band_figure(n, runs, dir);
      cp.finish();
      idx << "## Figure " << n << "\n\n![Figure " << n << "](" << o.files[0] << ")\n\n" << o.caption << "\n\nFiles:";
      for (const auto& f : o.files) idx << " [" << f << "](" << f << ")";
      idx << "\n\n";
    }
    write_file_atomic(dir / "index.md", idx.str());
  }
  const std::vector<ClaimRow> claims = ensemble_claims(res.rows);
  write_file_atomic(out / "validate.md",
                    "# Checks against the paper, over " + std::to_string(req.seeds) + " seeds\n\nWritten by `millviz figures --seeds` from the "
                    "ensemble in " + e.out.string() + " (its ensemble.md has the per-run medians and intervals) by the claims module "
                    "(validation/claims.h, docs/claims.md); claims.json holds the same rows. Bold: the primary definition, whose verdict "
                    "is the claim's; the others are the alternatives the paper's words allow.\n\n" + claims_markdown(claims));
  write_file_atomic(out / "claims.json", claims_json(claims));
  std::printf("wrote %s/seeds-*/ and validate.md (figures over %d seeds) in %.1f s\n", out.string().c_str(), req.seeds, seconds_since(t0));
  return res.status;
}

namespace {
// A run of `figures`, drawn with the scenes' seed, or, when it dies out with it (fewer than
// kDiesOutBelowIgnited particles ignited), with the first seed that spreads: the scenes' seed, then 1, 2,
// ... (kFallbackSeeds tried in all). When every seed tried dies out, the scenes' seed is drawn. The note
// says which seed is drawn and how many of those tried died out (index.md "Seeds", the panels' labels).
struct DrawnRun {
  RunData data;
  RunSummary sum;              // of the drawn run
  fs::path scene_seed_dir;     // the run folder of the scenes' seed (what the one-seed claims read)
  std::string tried_text;      // the seeds tried, in order
};
DrawnRun run_drawn_seed(const std::string& n, const Scene& s, const fs::path& out, int threads, bool progress,
                        TrajectoryStore& store, CommandProgress& cp) {
  constexpr int kFallbackSeeds = 16;
  const int own = static_cast<int>(s.seed);
  std::vector<std::pair<int, fs::path>> tried;  // seed, run folder
  RunSummary first, sum;
  for (int k = 0; k < kFallbackSeeds; ++k) {
    const int seed = k == 0 ? own : (k < own ? k : k + 1);  // the scenes' seed, then 1, 2, ... without it
    const fs::path dir = out / "runs" / (k == 0 ? n : n + "-seed" + std::to_string(seed));
    RunRequest r;
    r.scene_arg = n;
    if (k > 0) {  // a variant scene file: the run with another seed
      ensure_writable_dir(dir);
      write_file_atomic(dir / "scene.toml", "base = \"" + n + "\"\n\n[integration]\nseed = " + std::to_string(seed) + "\n");
      r.scene_arg = (dir / "scene.toml").string();
    }
    r.threads = threads, r.out_dir = dir, r.verbose = false, r.keep_trajectory = true;
    r.log_thread = log_thread_default(threads);
    r.engine_on_log_core = true;  // the runs go one after another: nothing else uses the log's core before the log
    r.store = &store, r.progress = progress, r.command = &cp;
    if (k > 0) cp.add_item(estimated_run_cost_s(s, 0, expected_end_s(s), threads));  // another seed: a new trajectory
    cp.start("run " + n + (k ? " seed " + std::to_string(seed) : ""));
    sum = run_scene(r);
    cp.finish();
    if (sum.status != kOk && sum.status != kNoIgnition) throw std::runtime_error("run " + n + " failed: " + sum.end_reason);
    if (k == 0) first = sum;
    tried.emplace_back(seed, dir);
    if (!dies_out(sum.ignited)) break;
  }
  DrawnRun d;
  const bool spread = !dies_out(sum.ignited);
  const auto& [seed, dir] = spread ? tried.back() : tried.front();
  d.data = load_run(n, dir);
  d.data.scene.seed = static_cast<std::uint64_t>(seed);
  d.sum = spread ? sum : first;
  d.scene_seed_dir = tried.front().second;
  for (const auto& t : tried) d.tried_text.append(" ").append(std::to_string(t.first));
  const std::string m = std::to_string(spread ? tried.size() - 1 : tried.size()), of = std::to_string(tried.size());
  if (tried.size() > 1)
    d.data.seed_note = spread ? "seed " + std::to_string(seed) + "; dies out in " + m + " of the " + of + " seeds tried"
                              : "seed " + std::to_string(seed) + "; dies out in all " + of + " seeds tried";
  return d;
}
}  // namespace

namespace {
// Progress over the runs and then the figures, each item weighted by its estimated cost (progress.h).
CommandProgress figures_progress(const Batch& batch, const TrajectoryStore& store, const std::set<int>& want, int threads,
                                 bool progress) {
  CommandProgress cp("figures", batch.scenes.size() + want.size(), progress);
  std::vector<double> costs = batch_run_costs(batch, store, threads);
  for (int n : want) costs.push_back(estimated_figure_cost_s(n));
  cp.set_costs(costs);
  return cp;
}
}  // namespace

int figures_command(const std::vector<std::string>& which, const std::string& out_dir, int threads, bool progress) {
  const std::set<int> want = parse_figures(which);
  const fs::path out = out_dir.empty() ? fs::path("out") / "figures" : fs::path(out_dir);
  ensure_writable_dir(out);
  // plan: only the runs the requested figures name, slowest reaction of each trajectory first
  std::set<std::string> names;
  for (const auto& r : figure_recipes())
    if (want.count(r.number)) names.insert(r.runs.begin(), r.runs.end());
  if (want.size() == figure_recipes().size()) names.insert("run03");  // `figures all`: every run the claims compare
  const Batch batch = make_batch(std::vector<std::string>(names.begin(), names.end()));
  const auto t0 = Clock::now();
  TrajectoryStore store(TrajectoryStore::default_dir());
  std::map<std::string, RunData> data;
  std::ostringstream runs_md, seeds_md;
  CommandProgress cp = figures_progress(batch, store, want, threads, progress);
  std::vector<RunRecord> records;
  for (std::size_t k = 0; k < batch.scenes.size(); ++k) {
    const std::string& n = batch.args[k];
    const Scene& s = batch.scenes[k];
    const DrawnRun dr = run_drawn_seed(n, s, out, threads, progress, store, cp);
    if (!dr.data.seed_note.empty()) seeds_md << "- " << n << ": " << dr.data.seed_note << " (tried in this order:" << dr.tried_text << ")\n";
    records.push_back(read_run_record(s, n, static_cast<int>(s.seed), dr.scene_seed_dir));  // the claims: the scenes' seed only
    const RunSummary& sum = dr.sum;
    data.emplace(n, dr.data);
    runs_md << "| " << n << " | " << s.frequency_hz << " | " << s.rate_constant_per_s << " | " << s.ignition_gap_m << " | "
            << s.alpha_min << " | " << dr.data.scene.seed << " | " << sum.source << " | " << fmt(std::round(sum.wall_s * 10) / 10) << " | "
            << sum.end_reason << " |\n";
  }
  std::ostringstream idx;
  idx << "# millviz figures\n\nmillviz " MILLVIZ_VERSION " (" MILLVIZ_GIT_REVISION "). Paper: Cincotti et al., Figures 2-6. "
         "Each figure has a PNG, an SVG, a PDF and the CSV of exactly the plotted data.\n\n";
  for (int n : want) {
    cp.start("figure " + std::to_string(n));
    const auto o = make_figure(n, data, out);
    cp.finish();
    idx << "## Figure " << n << "\n\n![Figure " << n << "](fig" << n << ".png)\n\n" << o.caption << "\n\nFiles:";
    for (const auto& f : o.files) idx << " [" << f << "](" << f << ")";
    idx << "\n\n";
  }
  idx << "## Seeds\n\nEach run is drawn with the embedded scenes' seed; a run that dies out with it (fewer than "
      << kDiesOutBelowIgnited << " particles ignited) is drawn with the first seed that spreads, trying the scenes' seed, "
         "then 1, 2, 3, ... (at most 16 seeds; when all die out, the scenes' seed is drawn), and its label says so. "
         "validate.md scores the scenes' seed only.\n\n" << (seeds_md.str().empty() ? std::string("No run died out.\n") : seeds_md.str())
      << "\n## Runs used\n\n| run | nu [Hz] | k [1/s] | d_ig [m] | alpha_min | seed | trajectory | wall time [s] | end |\n"
         "|---|---|---|---|---|---|---|---|---|\n" << runs_md.str() << "\nRun outputs (manifests with every parameter): `runs/<run>/`. "
         "Checks against the paper: [validate.md](validate.md).\n";
  write_file_atomic(out / "index.md", idx.str());
  const std::vector<ClaimRow> claims = evaluate_claims(records);
  write_file_atomic(out / "validate.md",
                    "# Checks against the paper, one seed\n\nThe paper's claims measured on the runs of these figures (the seeds in "
                    "index.md) by the claims module (validation/claims.h, docs/claims.md), the same code that scores an ensemble; "
                    "claims.json holds the same rows. One seed is one chaotic realisation: a rule that needs an interval over seeds "
                    "says \"single realisation\" (run `millviz figures all --seeds 16`). Bold: the primary definition, whose verdict "
                    "is the claim's.\n\n" + claims_markdown(claims));
  write_file_atomic(out / "claims.json", claims_json(claims));
  std::printf("wrote %s/ (index.md, validate.md, %zu figures) in %.1f s\n", out.string().c_str(), want.size(), seconds_since(t0));
  return kOk;
}

}  // namespace millviz
