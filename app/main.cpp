// millviz command line (CLI11). `millviz run01 ...` is shorthand for `millviz run run01 ...`.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "ensemble.h"
#include "gl_context.h"
#include "io.h"
#include "run.h"
#include "scene.h"
#include "serial.h"
#include "simulation.h"

using namespace millviz;

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  const std::set<std::string> commands = {"run", "render", "figures", "table1", "ensemble", "task", "collect", "convergence", "list", "check", "bench", "report", "cache", "help"};
  if (!args.empty() && args[0].rfind("-", 0) != 0 && !commands.count(args[0])) {
    // `millviz <scene> ...` is `millviz run <scene> ...` for an embedded scene or a scene file; anything
    // else is an unknown command
    const auto& names = embedded_scene_names();
    const bool scene = std::find(names.begin(), names.end(), args[0]) != names.end() || args[0].find('/') != std::string::npos ||
                       (args[0].size() > 5 && args[0].compare(args[0].size() - 5, 5, ".toml") == 0);
    if (!scene) {
      std::string list;
      for (const auto& c : commands) list += (list.empty() ? "" : ", ") + c;
      std::fprintf(stderr, "millviz: unknown command \"%s\"; commands: %s; or an embedded scene (millviz list) or a .toml scene file "
                           "as short for millviz run\n", args[0].c_str(), list.c_str());
      return kBadInput;
    }
    args.insert(args.begin(), "run");
  }

  CLI::App app{"millviz: DEM of one ball and powder in a SPEX 8000 vial, with a mechanically activated "
               "self-sustaining reaction (Cincotti et al. 2020)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(MILLVIZ_VERSION));

  // --gl on every command that draws with OpenGL (run, render, figures): the back end (render/gl_context.h)
  std::string gl_name = "auto";
  auto add_gl = [&](CLI::App* c) {
    c->add_option("--gl", gl_name, "OpenGL back end for images and video: auto (OSMesa if it loads, else EGL), osmesa, egl")
        ->check(CLI::IsMember({"auto", "osmesa", "egl"}));
  };

  RunRequest run;
  std::string out_dir;
  auto* run_cmd = app.add_subcommand("run", "simulate a scene and write its outputs to out/<scene>/");
  run_cmd->add_option("scene", run.scene_arg, "embedded scene name (see `millviz list`) or path to a .toml file")->required();
  run_cmd->add_option("--t-end", run.t_end_s, "horizon [s] (default: [reaction] max_time_s, or [integration] t_end_s without the reaction)")
      ->check(CLI::Range(0.0, 1e4));
  run_cmd->add_option("--threads", run.threads, "worker threads (results are identical for any count)")
      ->check(CLI::Range(1, 256));
  run_cmd->add_option("--out", out_dir, "output folder (default out/<scene>)");
  bool no_progress = false;
  run_cmd->add_flag("--no-progress", no_progress, "no progress line on stderr");
  add_gl(run_cmd);
  run_cmd->add_flag("--video", run.video, "also write out/<scene>/<scene>.mp4 (H.264, scene keys [render], [video])");
  run_cmd->add_option("--at", run.still_times_s, "also write PNG stills at these times [s]")->check(CLI::Range(0.0, 1e4));
  run_cmd->add_flag("--no-cache", run.no_cache, "neither read nor write the trajectory cache");
  run_cmd->add_option("--inject-nonfinite-at", run.inject_nonfinite_s,
                      "fault injection for tests: a particle's velocity becomes NaN at this time [s]")
      ->check(CLI::Range(0.0, 1e4));
  run_cmd->add_option("--checkpoint-every", run.checkpoint_every_s,
                      "wall seconds between checkpoints of the trajectory (default 60; 0: every 0.02 s simulated)")
      ->check(CLI::Range(0.0, 1e6));

  RunRequest still;
  std::string still_out;
  auto* render_cmd = app.add_subcommand("render", "simulate a scene up to the requested times and write PNG stills");
  render_cmd->add_option("scene", still.scene_arg, "scene name or path")->required();
  render_cmd->add_option("--at", still.still_times_s, "times of the stills [s]")->required()->check(CLI::Range(0.0, 1e4));
  render_cmd->add_option("--threads", still.threads, "worker threads")->check(CLI::Range(1, 256));
  render_cmd->add_option("--out", still_out, "output folder (default out/<scene>)");
  render_cmd->add_flag("--no-cache", still.no_cache, "neither read nor write the trajectory cache");
  add_gl(render_cmd);

  std::vector<std::string> fig_which;
  std::string fig_out;
  int fig_threads = 1;
  auto* fig_cmd = app.add_subcommand("figures", "the paper's Figures 2-6 with their data and a validation report");
  fig_cmd->add_option("which", fig_which, "figure numbers (2 3 4 5 6) or all (default all)");
  fig_cmd->add_option("--out", fig_out, "output folder (default out/figures)");
  fig_cmd->add_option("--threads", fig_threads, "worker threads")->check(CLI::Range(1, 256));
  add_gl(fig_cmd);
  bool fig_no_progress = false;
  fig_cmd->add_flag("--no-progress", fig_no_progress, "no progress lines on stderr");
  FiguresSeedsRequest fig_seeds;
  fig_seeds.seeds = 1;
  const std::string scenes_reading = load_scene("run01").reading;  // the embedded scenes' (scenes/base.toml)
  std::string fig_reading = scenes_reading, fig_ensemble;
  fig_cmd->add_option("--seeds", fig_seeds.seeds, "with N > 1: Figures 3, 4(b), 5, 6 over seeds 1..N (median, 5-95 % band)")
      ->check(CLI::Range(1, 10000));
  fig_cmd->add_option("--reading", fig_reading, "with --seeds: design, literal or both (default: the embedded scenes', " + scenes_reading + ")")->check(CLI::IsMember({"design", "literal", "both"}));
  fig_cmd->add_option("--jobs", fig_seeds.jobs, "with --seeds: worker processes")->check(CLI::Range(1, 256));
  fig_cmd->add_option("--ensemble", fig_ensemble, "with --seeds: the ensemble folder to run or reuse (default out/ensemble)");

  std::string conv_scene, conv_out;
  std::vector<double> conv_dts;
  std::vector<std::string> conv_schemes;
  double conv_t_end = 0.12, conv_t_short = 1e-3;
  int conv_threads = 1;
  auto* conv_cmd = app.add_subcommand("convergence", "error against wall time over time steps and wall schemes");
  conv_cmd->add_option("scene", conv_scene, "scene name or path")->required();
  conv_cmd->add_option("--dt", conv_dts, "time steps [s] (default 20e-6 down to 0.3125e-6, halving)")->check(CLI::Range(1e-9, 1e-4));
  conv_cmd->add_option("--schemes", conv_schemes, "wall schemes: explicit, exact (default both)");
  conv_cmd->add_option("--t-end", conv_t_end, "long horizon after the branch point [s] (impact statistics, alpha_cum)")->check(CLI::Range(1e-4, 10.0));
  conv_cmd->add_option("--t-short", conv_t_short, "trajectory-error horizon after the branch point [s]")->check(CLI::Range(1e-5, 1.0));
  conv_cmd->add_option("--threads", conv_threads, "worker threads")->check(CLI::Range(1, 256));
  conv_cmd->add_option("--out", conv_out, "output folder (default out/convergence/<scene>)");

  int table_threads = 1;
  bool table_no_cache = false;
  std::string table_out;
  auto* table_cmd = app.add_subcommand("table1", "all sixteen runs of Table 1 from three trajectories, with a summary");
  table_cmd->add_option("--threads", table_threads, "worker threads")->check(CLI::Range(1, 256));
  table_cmd->add_option("--out", table_out, "output folder (default out/; one folder per run)");
  table_cmd->add_flag("--no-cache", table_no_cache, "do not reuse cached trajectories from earlier commands");
  bool table_no_progress = false;
  table_cmd->add_flag("--no-progress", table_no_progress, "no progress lines on stderr");
  std::string table_keys;
  table_cmd->add_option("--keys", table_keys,
                        "a TOML file of scene keys applied to every run after its own (no base key), e.g. [contacts] "
                        "reading = \"design\"; the runs' scenes are written to OUT/table1-scenes/");

  EnsembleRequest ens;
  std::string ens_reading = scenes_reading, ens_out;
  bool ens_no_progress = false;
  auto* ens_cmd = app.add_subcommand("ensemble", "seeds of each run: per-seed results and summaries over the seeds");
  ens_cmd->add_option("scenes", ens.scenes, "scene names or paths, or table1 (runs 1-16)")->required();
  ens_cmd->add_option("--seeds", ens.seeds, "seeds 1..N of each run (default 8)")->check(CLI::Range(1, 10000));
  ens_cmd->add_option("--reading", ens_reading, "contact reading of every member: design, literal or both (default: the embedded scenes', " + scenes_reading + ")")
      ->check(CLI::IsMember({"design", "literal", "both"}));
  auto* ens_jobs = ens_cmd->add_option("--jobs", ens.jobs, "worker processes (default 1)")->check(CLI::Range(1, 256));
  auto* ens_threads = ens_cmd->add_option("--threads", ens.threads, "engine threads per worker")->check(CLI::Range(1, 256));
  auto* ens_out_opt = ens_cmd->add_option("--out", ens_out, "output folder (default out/ensemble)");
  ens_cmd->add_flag("--keep-logs", ens.keep_logs, "keep each trajectory in the cache after all its runs are written");
  ens_cmd->add_flag("--no-progress", ens_no_progress, "no progress line on stderr");
  std::string ens_plan, ens_slurm, ens_cache;
  SlurmOptions ens_sl;
  auto* ens_plan_opt = ens_cmd->add_option("--plan", ens_plan, "write the plan DIR/plan.json (DIR: the ensemble folder) and run nothing");
  auto* ens_slurm_opt = ens_cmd->add_option("--slurm", ens_slurm, "write the plan and DIR/sweep.sbatch, a Slurm array job of its tasks");
  ens_cmd->add_option("--cache", ens_cache, "trajectory cache folder (default: the user's cache; with --plan/--slurm DIR/cache)");
  ens_cmd->add_option("--checkpoint-every", ens.checkpoint_every_s,
                      "wall seconds between checkpoints of a trajectory (default 60; 0: every 0.02 s simulated)")
      ->check(CLI::Range(0.0, 1e6));
  ens_cmd->add_option("--partition", ens_sl.partition, "with --slurm: the partition (default: the cluster's)")->needs(ens_slurm_opt);
  ens_cmd->add_option("--time", ens_sl.time, "with --slurm: wall-time limit of one task (Slurm format, e.g. 2:00:00)")->needs(ens_slurm_opt);
  ens_cmd->add_option("--cpus-per-task", ens_sl.cpus_per_task, "with --slurm: CPUs of a task, its engine threads (default 1)")
      ->check(CLI::Range(1, 256))
      ->needs(ens_slurm_opt);
  ens_cmd->add_option("--max-running", ens_sl.max_running, "with --slurm: at most M tasks at once (the array's %M)")
      ->check(CLI::Range(1, 100000))
      ->needs(ens_slurm_opt);
  ens_cmd->add_flag("--submit", ens.submit, "with --slurm: submit it with sbatch and print the job id")->needs(ens_slurm_opt);
  ens_plan_opt->excludes(ens_slurm_opt)->excludes(ens_out_opt)->excludes(ens_jobs);
  ens_slurm_opt->excludes(ens_out_opt)->excludes(ens_jobs)->excludes(ens_threads);

  std::string task_dir;
  int task_index = -1, task_threads = 0;
  auto* task_cmd = app.add_subcommand("task", "run one task of a plan (millviz ensemble --plan/--slurm) into DIR/tasks/<index>/");
  task_cmd->add_option("dir", task_dir, "the plan's folder (holds plan.json)")->required();
  task_cmd->add_option("index", task_index, "task index, 0 <= index < number of tasks")->required();
  task_cmd->add_option("--threads", task_threads, "engine threads (default: the plan's)")->check(CLI::Range(1, 256));

  std::string coll_dir;
  bool coll_resubmit = false, coll_submit = false;
  std::string coll_partition, coll_time;
  int coll_cpus = 0, coll_max = 0;
  auto* coll_cmd = app.add_subcommand("collect", "merge a plan's finished tasks into the ensemble's outputs; name the missing ones");
  coll_cmd->add_option("dir", coll_dir, "the plan's folder (holds plan.json)")->required();
  auto* coll_resub = coll_cmd->add_flag("--resubmit", coll_resubmit, "write DIR/resubmit.sbatch, an array of only the missing tasks");
  coll_cmd->add_flag("--submit", coll_submit, "with --resubmit: submit it with sbatch and print the job id")->needs(coll_resub);
  auto* coll_part = coll_cmd->add_option("--partition", coll_partition, "with --resubmit: the partition (default: the plan's)")->needs(coll_resub);
  auto* coll_t = coll_cmd->add_option("--time", coll_time, "with --resubmit: wall-time limit of one task (default: the plan's)")->needs(coll_resub);
  auto* coll_c = coll_cmd->add_option("--cpus-per-task", coll_cpus, "with --resubmit: CPUs (threads) of a task (default: the plan's)")
                     ->check(CLI::Range(1, 256))
                     ->needs(coll_resub);
  auto* coll_m = coll_cmd->add_option("--max-running", coll_max, "with --resubmit: at most M tasks at once (default: the plan's)")
                     ->check(CLI::Range(1, 100000))
                     ->needs(coll_resub);

  std::string report_out;
  auto* report_cmd = app.add_subcommand("report", "an HTML page over the outputs folder: DIR/report/index.html (offline)");
  report_cmd->add_option("--out", report_out, "the outputs folder of table1, figures, ensemble and run01 (default out)");

  auto* cache_cmd = app.add_subcommand("cache", "what the trajectory cache holds, and cleaning it (safe while other millviz processes run)");
  cache_cmd->require_subcommand(1);
  auto* cache_list = cache_cmd->add_subcommand("list", "every cached trajectory: scene, seed, reading, simulated time, size, last use");
  double cache_days = -1;
  bool cache_all = false;
  auto* cache_clean = cache_cmd->add_subcommand("clean", "remove cached trajectories (those another process uses are kept)");
  auto* days_opt = cache_clean->add_option("--older-than", cache_days, "remove those not used for DAYS days")->check(CLI::Range(0.0, 1e5));
  cache_clean->add_flag("--all", cache_all, "remove every trajectory")->excludes(days_opt);

  auto* list_cmd = app.add_subcommand("list", "list the embedded scenes with their Table 1 values");

  std::string check_scene;
  double check_dt = -1;
  auto* check_cmd = app.add_subcommand("check", "print per contact class the stability and accuracy figures");
  check_cmd->add_option("scene", check_scene, "scene name or path")->required();
  check_cmd->add_option("--dt", check_dt, "time step [s] to analyse instead of the scene's")->check(CLI::Range(1e-12, 1e-3));

  int bench_threads = 1, bench_reps = 3;
  long bench_steps = 13699;  // one swing at 14.6 Hz: averages over the phases of the swing
  std::string bench_reading, bench_scene = "run01";  // reading empty: the scene's own
  auto* bench_cmd = app.add_subcommand("bench", "particle-steps per second on the paper scene after relaxation");
  bench_cmd->add_option("--scene", bench_scene, "scene to time (default run01, the paper scene)");
  bench_cmd->add_option("--threads", bench_threads, "worker threads")->check(CLI::Range(1, 256));
  bench_cmd->add_option("--reading", bench_reading, "contact assignment (default: the scene's own)")->check(CLI::IsMember({"design", "literal"}));
  bench_cmd->add_option("--steps", bench_steps, "timed steps per repetition")->check(CLI::Range(1L, 100000000L));
  int bench_particles = 0;
  bench_cmd->add_option("--particles", bench_particles,
                        "N particles in the same vial (initial array packed to fit; same particle size), to show cost O(N)")
      ->check(CLI::Range(1, 200000));
  std::string bench_vial = "same";
  bench_cmd->add_option("--vial", bench_vial,
                        "with --particles: same (the scene's vial, a denser powder) or scaled (every length times "
                        "(N/N0)^(1/3): the same powder density)")
      ->check(CLI::IsMember({"same", "scaled"}));
  bench_cmd->add_option("--reps", bench_reps, "repetitions (the median is reported)")->check(CLI::Range(1, 101));
  std::string bench_mode = "step";
  bench_cmd->add_option("--mode", bench_mode,
                        "step: DEM throughput; proximity: with the proximity log recorded (its overhead); "
                        "proximity-thread: the log recorded on its own thread beside the engine (its wall-clock overhead "
                        "given a second core); replay: the scene's reaction replayed on its cached trajectory (run the scene first)")
      ->check(CLI::IsMember({"step", "proximity", "proximity-thread", "replay"}));
  std::string bench_file;
  bench_cmd->add_option("--trajectory", bench_file, "replay mode: trajectory file to replay on (default: the scene's cache entry)");

  std::vector<char*> cargs;
  std::string prog = argv[0];
  cargs.push_back(prog.data());
  for (auto& a : args) cargs.push_back(a.data());
  try {
    app.parse(static_cast<int>(cargs.size()), cargs.data());
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : kBadInput;
  }
  try {
    set_default_gl_backend(gl_backend_from_name(gl_name));
    if (*run_cmd) {
      run.out_dir = out_dir;
      run.progress = !no_progress;
      return run_command(run);
    }
    if (*render_cmd) {
      still.out_dir = still_out;
      // the stills must lie within the scene's horizon, as run's --at must ([reaction] max_time_s, or
      // [integration] t_end_s without the reaction); the run stops at the last still
      const Scene sc = load_scene(still.scene_arg);
      const double horizon = sc.reaction_enabled ? sc.max_time_s : sc.t_end_s;
      double last = 0;
      for (double t : still.still_times_s) {
        if (t > horizon + 0.5 * sc.dt_s)
          throw SceneError("--at " + fmt_sig(t, 12) + " is beyond the scene's horizon " + fmt_sig(horizon, 12) + " s (" +
                           (sc.reaction_enabled ? "[reaction] max_time_s" : "[integration] t_end_s") + "); accepted range: 0 <= value <= " +
                           fmt_sig(horizon, 12) + " [s]");
        last = std::max(last, t);
      }
      still.t_end_s = last;
      return run_command(still);
    }
    if (*conv_cmd) return convergence_command(conv_scene, conv_dts, conv_schemes, conv_t_end, conv_t_short, conv_threads, conv_out);
    if (*fig_cmd && fig_seeds.seeds <= 1 && (fig_cmd->count("--reading") > 0 || fig_cmd->count("--jobs") > 0 ||
                                             fig_cmd->count("--ensemble") > 0)) {
      // the seed-1 figures use the embedded scenes as they are, with their reading: say so rather than ignore it
      std::cerr << "millviz: figures: --reading, --jobs and --ensemble work with --seeds N (N > 1); the seed-1 figures "
                   "use the embedded scenes' reading (" << scenes_reading << ")\n";
      return kBadInput;
    }
    if (*fig_cmd && fig_seeds.seeds > 1) {
      fig_seeds.which = fig_which, fig_seeds.out = fig_out, fig_seeds.ensemble = fig_ensemble, fig_seeds.threads = fig_threads;
      fig_seeds.progress = !fig_no_progress;
      fig_seeds.readings = fig_reading == "both" ? std::vector<std::string>{"design", "literal"} : std::vector<std::string>{fig_reading};
      return figures_seeds_command(fig_seeds);
    }
    if (*fig_cmd) return figures_command(fig_which, fig_out, fig_threads, !fig_no_progress);
    if (*table_cmd) return table1_command(table_threads, table_out, table_no_cache, !table_no_progress, table_keys);
    if (*ens_cmd) {
      ens.readings = ens_reading == "both" ? std::vector<std::string>{"design", "literal"} : std::vector<std::string>{ens_reading};
      ens.out = ens_out;
      ens.progress = !ens_no_progress;
      ens.cache = ens_cache;
      if (!ens_plan.empty() || !ens_slurm.empty()) ens.plan_only = true, ens.out = ens_plan.empty() ? ens_slurm : ens_plan;
      if (!ens_slurm.empty()) ens.slurm = ens_sl;
      return ensemble_command(ens);
    }
    if (*task_cmd) return task_command(task_dir, task_index, task_threads);
    if (*coll_cmd) {
      SlurmOverrides over;
      if (coll_part->count()) over.partition = coll_partition;
      if (coll_t->count()) over.time = coll_time;
      if (coll_c->count()) over.cpus_per_task = coll_cpus;
      if (coll_m->count()) over.max_running = coll_max;
      return collect_command(coll_dir, coll_resubmit, coll_submit, over);
    }
    if (*report_cmd) return report_command(report_out);
    if (*cache_list) return cache_list_command();
    if (*cache_clean) return cache_clean_command(cache_days, cache_all);
    if (*list_cmd) return list_command();
    if (*check_cmd) return check_command(check_scene, check_dt);
    if (*bench_cmd) return bench_command(bench_scene, bench_threads, bench_reading, bench_steps, bench_reps, bench_mode, bench_file,
                                         bench_particles, bench_vial);
  } catch (const SceneError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kBadInput;
  } catch (const CorruptFileError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kBadInput;
  } catch (const WriteError& e) {
    std::cerr << "millviz: " << e.what() << " (the files written before it are intact)\n";
    return kRuntimeFailure;
  } catch (const OutputError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kBadInput;
  } catch (const UnstableSchemeError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kRefused;
  } catch (const std::exception& e) {
    std::cerr << "millviz: error: " << e.what() << "\n";
    return kRuntimeFailure;
  }
  return kOk;
}
