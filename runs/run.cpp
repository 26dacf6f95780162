#include "run.h"

#include <thread>

#include <cmath>
#include <iostream>

#include "io.h"
#include "pipeline.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

// Messages at the end of a run; returns the run's exit status.
int report_run(const RunRequest& req, const RunPlan& plan, const Advance& adv, const ReactionOutputs& ro,
               bool has_reaction, const fs::path& inspect) {
  int status = adv.status;
  if (status != kOk)
    std::cerr << "millviz: " << adv.failure << "\n  outputs written so far are in " << plan.out.string()
              << "\n  the state at that step is saved for inspection in " << inspect.string() << "\n";
  if (ro.status != kOk) {
    std::cerr << "millviz: " << ro.end_reason << "\n";
    status = ro.status;
  } else if (has_reaction && req.verbose) {
    std::cout << ro.end_reason << "\n";
  }
  return status;
}

}  // namespace

RunSummary run_scene(const RunRequest& req) {
  const auto t_start = Clock::now();
  const RunPlan plan = plan_run(req);
  const Scene& scene = plan.scene;
  RunSummary sum;
  sum.scene = scene.name;

  // The trajectory: from the store (or this run's checkpoint) when it serves, else a new one.
  TrajectoryStore no_store{fs::path()};
  TrajectoryStore& store = req.store ? *req.store : no_store;
  const bool reuse = req.inject_nonfinite_s < 0;  // a fault is injected into a fresh simulation only
  TrajectoryStore::Found found = store.find(scene, plan.needs, plan.out / run_files::kCheckpoint, req.threads, reuse);
  Trajectory& traj = *found.trajectory;
  const long cached_steps = traj.steps();
  if (req.inject_nonfinite_s >= 0)
    traj.inject_nonfinite(std::lround(req.inject_nonfinite_s / scene.dt_s), scene.particle_count / 2);

  std::unique_ptr<VideoPipe> video;
  if (req.video) video = std::make_unique<VideoPipe>(scene, plan.out / run_files::video(scene.name));
  const Advance adv = advance_until_decided(req, plan, traj, found.file, video.get());
  if (adv.status == kOk && adv.extended && store.enabled()) {
    traj.save(found.file);
    TrajectoryStore::describe(found.file, scene, traj.steps());
  }
  if (adv.status == kOk && !store.enabled() && fs::exists(found.file)) fs::remove(found.file);
  const fs::path inspect = plan.out / run_files::kNonFiniteCheckpoint;
  if (adv.status != kOk) traj.save(inspect);  // for inspection (Trajectory::load); the cache keeps its last good state

  RunFolder folder(plan.out);
  const ReactionResult* rr = plan.with_reaction && adv.status == kOk ? &adv.replay.result : nullptr;
  write_mechanics_outputs(plan, traj, adv, rr, folder);
  ReactionOutputs ro;
  ro.end_reason = adv.status == kOk ? "t_end reached" : "non-finite state";
  if (rr) {
    ro = write_reaction_outputs(plan, adv, *rr, folder);
    sum.t01 = ro.curve.t01_s, sum.t05 = ro.curve.t05_s, sum.t09 = ro.curve.t09_s;
    sum.alpha_cum_final = ro.curve.final_alpha_cum, sum.ignited = rr->ignited_count();
  }
  nlohmann::ordered_json images;
  if (adv.status == kOk && (req.video || !plan.still_steps.empty()))
    images = write_images(req, plan, traj, adv, rr, cached_steps, video.get(), folder);

  std::vector<std::string> outputs = folder.written();
  outputs.push_back(run_files::kManifest);
  const ManifestInputs mi{req, plan, traj, adv, found, cached_steps, t_start, ro.end_reason, rr ? &ro.json : nullptr, &images};
  const nlohmann::ordered_json m = manifest_json(mi, outputs);
  write_file_atomic(folder.path(run_files::kManifest), m.dump(2) + "\n");
  for (const auto& w : m["warnings"]) std::fprintf(stderr, "millviz: warning: %s\n", w.get<std::string>().c_str());
  sum.status = report_run(req, plan, adv, ro, rr != nullptr, inspect);
  if (sum.status == kOk && store.enabled() && req.keep_trajectory) store.hold(found.file, std::move(found.trajectory));
  sum.wall_s = seconds_since(t_start);
  sum.end_reason = ro.end_reason;
  sum.source = m["trajectory"]["source"];
  if (req.verbose)
    std::cout << "wrote " << plan.out.string() << "/ (" << outputs.size() << " files): " << adv.end << " steps, "
              << fmt_sig(static_cast<double>(adv.end) * scene.dt_s, 6) << " s simulated; trajectory: " << sum.source << "; "
              << fmt_sig(sum.wall_s, 3) << " s\n";
  return sum;
}

bool log_thread_default(int engine_threads, int processes) {
  const long cores_needed = static_cast<long>(std::max(processes, 1)) * (std::max(engine_threads, 1) + 1);
  return cores_needed <= static_cast<long>(std::thread::hardware_concurrency());
}

int run_command(const RunRequest& req) {
  TrajectoryStore store(req.no_cache ? fs::path() : TrajectoryStore::default_dir());
  RunRequest r = req;
  r.store = &store;
  r.log_thread = log_thread_default(req.threads);
  // nothing else runs in this process before the log starts, but the video's thread (measured: no gain
  // with it, the engine's second thread and the drawing thread then share the log's core)
  r.engine_on_log_core = !req.video;
  return run_scene(r).status;
}

}  // namespace millviz
