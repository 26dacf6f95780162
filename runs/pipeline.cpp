#include "pipeline.h"

#include "claims.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "claims.h"
#include "frames.h"
#include "git_revision.h"
#include "initial_state.h"
#include "io.h"
#include "observers.h"
#include "progress.h"
#include "simulation.h"

namespace millviz {

namespace fs = std::filesystem;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

namespace {

// A run's progress on stderr: on a terminal one line refreshed at most every 0.5 s, otherwise a plain
// line at most every 10 s. Inside a command of several runs (`command`), it names the run ("[4/16
// run09]"), reports the share of the run done to the command and gives the whole command's ETA. The run's
// end is its expected end (expected_end_s) until the replay decides it (set_end), never beyond the
// horizon; frames drawn from a recorded trajectory count as their own stage (frames()).
class Progress {
 public:
  Progress(bool enabled, const RunPlan& p, int threads, CommandProgress* command, std::function<void(double, double)> callback = {})
      : on_(enabled), tty_(isatty(STDERR_FILENO) != 0), total_(p.total_steps), dt_(p.scene.dt_s), scene_(p.scene),
        threads_(threads), command_(command), callback_(std::move(callback)), t0_(Clock::now()), last_(t0_) {
    end_ = std::min(total_, std::lround(expected_end_s(p.scene) / dt_));
  }
  void set_end(long e) { end_ = std::clamp(e, 0L, total_); }
  void update(long step) {
    if (!on_ && !callback_) return;
    if (first_ < 0) first_ = step, t0_ = Clock::now(), last_ = t0_;  // a run extending a cached trajectory starts there
    if (!due() && step < total_) return;
    if (callback_) callback_(step * dt_, total_ * dt_);
    const double el = seconds_since(t0_);
    const double rate = el > 0 ? (step - first_) / el : 0;
    const long end = std::max(end_, step);
    const double eta = rate > 0 ? (end - step) / rate : -1;
    if (command_)  // the share done of the run's estimated cost, which follows its end as the replay learns it
      command_->item_progress(static_cast<double>(step - first_) / std::max(1L, end - first_),
                              estimated_run_cost_s(scene_, first_ * dt_, end * dt_, threads_));
    if (!on_) return;
    print("t = " + fixed4(step * dt_) + " s of " + fixed4(end * dt_) + " (horizon " + fixed4(total_ * dt_) + ")   " +
          fmt_sig(rate, 3) + " steps/s   ETA " + (eta >= 0 ? fmt_duration(eta) : std::string("-")));
  }
  // Frames drawn from the recorded trajectory before any step is simulated: `done` of `total` pushed to
  // the video (while the engine advances, the step line speaks for both).
  void frames(long done, long total) {
    if (!on_ || first_ >= 0) return;
    if (frames_first_ < 0) frames_first_ = done, frames_t0_ = Clock::now();
    if (!due() && done < total) return;
    const double el = seconds_since(frames_t0_);
    const double rate = done > frames_first_ && el > 0 ? (done - frames_first_) / el : 0;
    print("video frame " + std::to_string(done) + " of " + std::to_string(total) + " (recorded trajectory)   ETA " +
          (rate > 0 ? fmt_duration((total - done) / rate) : std::string("-")));
  }
  static std::string fixed4(double t_s) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4f", t_s);
    return b;
  }
  void done() {
    if (on_ && tty_ && printed_) std::fprintf(stderr, "\n");
  }

 private:
  bool due() {
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < (tty_ ? 0.5 : 10.0)) return false;
    last_ = now;
    return true;
  }
  void print(const std::string& what) {
    std::string line = "  " + (command_ ? command_->prefix() : std::string()) + what;
    if (command_) {
      const double all = command_->eta_s(-1);
      line += "   all: " + (all >= 0 ? fmt_duration(all) : std::string("-"));
    }
    std::fprintf(stderr, tty_ ? "\r%s   " : "%s\n", line.c_str());
    std::fflush(stderr);
    printed_ = true;
  }
  bool on_, tty_, printed_ = false;
  long total_, end_, first_ = -1, frames_first_ = -1;
  double dt_;
  const Scene& scene_;
  int threads_;
  CommandProgress* command_;
  std::function<void(double, double)> callback_;
  Clock::time_point t0_, last_, frames_t0_;
};

}  // namespace

// Proximity thresholds recorded by default: every d_ig of the embedded scenes that share this scene's
// trajectory, and the scene's own (docs/outputs.md "Trajectory cache, reaction replay and resumption").
std::vector<double> shared_proximity_thresholds(const Scene& scene) {
  std::vector<double> d = {scene.ignition_gap_m};
  const std::string h = mechanical_input_hash(scene);
  for (const auto& n : embedded_scene_names()) {
    Scene o = load_scene(n);
    if (o.reaction_enabled && mechanical_input_hash(o) == h) d.push_back(o.ignition_gap_m);
  }
  std::sort(d.begin(), d.end());
  d.erase(std::unique(d.begin(), d.end()), d.end());
  return d;
}

namespace {

// The end step the recorded trajectory implies (-1: undecided, extend further).
long decide_end(const RunRequest& req, const RunPlan& p, const Trajectory& traj, const Advance& a) {
  long e = -1;
  if (!p.with_reaction) {
    e = p.total_steps;
  } else if (a.reaction_end >= 0) {
    e = a.reaction_end;
    if (req.video) {  // frames go on until every ignited particle has alpha >= 0.99
      double last = 0;
      for (int id : a.replay.result.order) last = std::max(last, a.replay.result.t_ig[id]);
      const double until = last + jmak_time(p.params.k_per_s, p.params.n, 0.99);  // Eq. (2) inverted
      e = std::max(e, static_cast<long>(std::ceil(until / p.scene.dt_s)));
    }
  }
  if (e >= 0) e = std::min(p.total_steps, std::max(e, p.last_output_step));
  if (e < 0 && traj.steps() >= p.total_steps) e = p.total_steps;
  return e;
}

}  // namespace


namespace {
// The steps of the scene's snapshots and histograms and of the stills, and the last of them within the
// horizon (the run must reach it): plan_run's and replay_run's.
void set_output_steps(RunPlan& p, const std::vector<double>& still_times_s) {
  const double dt = p.scene.dt_s;
  p.snapshot_steps = steps_for_times(p.scene.snapshot_times_s, dt);
  p.histogram_steps = steps_for_times(p.scene.histogram_times_s, dt);
  p.still_steps = steps_for_times(still_times_s, dt);
  p.spread_candidates.clear();
  if (p.scene.snapshot_count > 0)  // the run's end is not known yet: candidates every 1/128 of the horizon
    for (int k = 0; k <= 128; ++k) p.spread_candidates.push_back(std::lround(static_cast<double>(p.total_steps) * k / 128));
  p.last_output_step = 0;  // (the candidates do not hold a run back)
  for (const auto* v : {&p.snapshot_steps, &p.histogram_steps, &p.still_steps})
    for (long st : *v)
      if (st <= p.total_steps) p.last_output_step = std::max(p.last_output_step, st);
}
}  // namespace

ReplayedRun replay_run(const Trajectory& traj, const Scene& scene) {
  RunPlan p;  // what plan_run decides of a run without stills or video, with nothing written
  p.scene = scene;
  p.with_reaction = true;
  p.t_end_s = scene.max_time_s;
  p.total_steps = std::lround(p.t_end_s / scene.dt_s);
  p.params = ReactionParams::from(scene);
  set_output_steps(p, {});
  Advance a;
  a.replay = replay_reaction(traj, p.params, scene.dt_s, scene.seed, p.total_steps);
  a.reaction_end = a.replay.end_step;
  ReplayedRun r;
  r.end_step = decide_end(RunRequest{}, p, traj, a);
  const ReactionResult& rr = a.replay.result;
  const bool all = rr.ignited_count() == scene.particle_count;
  const long last = r.end_step >= 0 ? r.end_step : traj.steps();  // undecided: up to what is recorded
  r.curve = alpha_cum_curve(rr, scene.alpha_cum_interval_s, all ? p.t_end_s : static_cast<double>(last) * scene.dt_s);
  r.replay = std::move(a.replay);
  return r;
}

RunPlan plan_run(const RunRequest& req) {
  RunPlan p;
  p.scene = load_scene(req.scene_arg);
  const Scene& scene = p.scene;
  p.with_reaction = scene.reaction_enabled;
  // Horizon: --t-end if given; else the reaction's max_time_s (the run stops earlier once alpha_cum
  // reaches 1 - 1e-6 or the reaction dies out), or t_end_s for a mechanics-only scene.
  p.t_end_s = req.t_end_s >= 0 ? req.t_end_s : (p.with_reaction ? scene.max_time_s : scene.t_end_s);
  if (!std::isfinite(p.t_end_s) || p.t_end_s > 1e4)
    throw SceneError("--t-end " + fmt(p.t_end_s) + " is out of range; accepted range: 0 <= value <= 10000 [s]");
  require_stable(scene);
  const double dt = scene.dt_s;
  p.total_steps = std::lround(p.t_end_s / dt);
  for (double t : req.still_times_s)
    if (t > p.t_end_s + 0.5 * dt)
      throw SceneError("--at " + fmt(t) + " is beyond the run's horizon " + fmt(p.t_end_s) +
                       " s; accepted range: 0 <= value <= " + fmt(p.t_end_s) + " [s]");
  (void)initial_state(scene);  // its SceneError (an array that does not fit) before anything is created
  // Only now, with every input checked, the output folders.
  p.out = req.out_dir.empty() ? fs::path("out") / scene.name : req.out_dir;
  ensure_writable_dir(p.out);
  // snapshots/ is created when its first file is written (an interrupted run leaves no empty folder)
  // What the outputs need of the mechanics.
  p.params = ReactionParams::from(scene);
  set_output_steps(p, req.still_times_s);
  p.frame_every = std::max(1L, std::lround(scene.frame_interval_s / dt));
  TrajectoryNeeds& needs = p.needs;
  needs.energy = scene.energy_balance;
  needs.compactness = scene.compactness_log;
  if (p.with_reaction) {
    needs.thresholds_m = req.thresholds_m.empty() ? shared_proximity_thresholds(scene) : req.thresholds_m;
    needs.thresholds_m.push_back(scene.ignition_gap_m);
    needs.t_relax_s = p.params.t_relax_s;
  }
  needs.frame_every = req.video ? p.frame_every : 0;
  needs.frame_steps = p.still_steps;
  needs.snapshot_steps = p.snapshot_steps;
  needs.snapshot_steps.insert(needs.snapshot_steps.end(), p.histogram_steps.begin(), p.histogram_steps.end());
  needs.snapshot_steps.insert(needs.snapshot_steps.end(), p.spread_candidates.begin(), p.spread_candidates.end());
  return p;
}

Advance advance_until_decided(const RunRequest& req, const RunPlan& p, Trajectory& traj, const fs::path& store_file,
                              VideoPipe* video) {
  Advance a;
  traj.set_log_thread(req.log_thread);
  // The core kept for the log's thread (RunRequest::log_thread) is idle until the log starts: the engine
  // steps on it too until then, when the run asks (the same bits; no effect once the log has started).
  a.threads_before_log = req.threads;
  if (req.log_thread && req.engine_on_log_core && traj.set_threads_before_log(req.threads + 1))
    a.threads_before_log = req.threads + 1;
  Progress progress(req.progress, p, req.threads, req.command, req.on_progress);
  long video_done = -1, pushed = 0;  // last step whose frame went to the video; frames pushed
  auto feed_video = [&](long upto) {  // ignitions up to `upto` are final: the replay is causal
    if (!video) return;
    const ReactionResult* rr = p.with_reaction ? &a.replay.result : nullptr;
    const long total = upto / p.frame_every + 1;  // frames up to `upto` (a recorded trajectory's: all at once)
    for (auto it = traj.frames().upper_bound(video_done); it != traj.frames().end() && it->first <= upto; ++it)
      if (it->first % p.frame_every == 0) video->push(it->second, rr), progress.frames(++pushed, total);
    video_done = std::max(video_done, upto);
  };
  const auto t0 = Clock::now();
  auto last_save = Clock::now();
  const long chunk = std::max(1L, std::lround(0.02 / p.scene.dt_s));
  for (;;) {
    // Decide the end from what is recorded; extend the trajectory while it is undecided.
    if (p.with_reaction) {
      const auto r0 = Clock::now();
      a.replay = replay_reaction(traj, p.params, p.scene.dt_s, p.scene.seed, p.total_steps);
      a.replay_ms += std::chrono::duration<double, std::milli>(Clock::now() - r0).count();
      if (!a.replay.log_sufficient) throw std::logic_error("proximity log starts after the first ignition");
      a.reaction_end = a.replay.end_step;
    }
    const long e = decide_end(req, p, traj, a);
    if (e >= 0) progress.set_end(e);
    if (e >= 0 && e <= traj.steps()) {
      a.end = e;
      feed_video(e);
      break;
    }
    feed_video(traj.steps());  // undecided: the end lies beyond what is recorded
    // chunks of 0.02 s, growing with the trajectory (an eighth of it), so that replays stay few
    const long target = std::min(p.total_steps, std::max(traj.steps() + std::max(chunk, traj.steps() / 8), e));
    try {
      traj.extend(target, [&](long st) { progress.update(st); });
      a.extended = true;
    } catch (const NonFiniteError& ex) {
      a.failure = ex.what();
      a.status = kNonFinite;
      a.end = traj.steps();
      break;
    }
    const double since = std::chrono::duration<double>(Clock::now() - last_save).count();
    if (req.checkpoint_every_s >= 0 && since >= req.checkpoint_every_s) {
      traj.save(store_file);  // a kill after this resumes from here
      last_save = Clock::now();
    }
  }
  progress.done();
  a.dem_wall_s = seconds_since(t0);
  return a;
}

std::vector<long> snapshot_steps_written(const RunPlan& p, long end) {
  std::vector<long> st = p.snapshot_steps;
  const int n = p.scene.snapshot_count;
  for (int j = 0; j < n && !p.spread_candidates.empty(); ++j) {  // the candidate nearest j/(n-1) of the end
    const double want = n == 1 ? static_cast<double>(end) : static_cast<double>(end) * j / (n - 1);
    long best = p.spread_candidates.front();
    for (long c : p.spread_candidates)
      if (c <= end && std::abs(static_cast<double>(c) - want) < std::abs(static_cast<double>(best) - want)) best = c;
    st.push_back(best);
  }
  std::sort(st.begin(), st.end());
  st.erase(std::unique(st.begin(), st.end()), st.end());
  return st;
}

void write_mechanics_outputs(const RunPlan& p, const Trajectory& traj, const Advance& a, const ReactionResult* rr,
                             RunFolder& folder) {
  const Scene& scene = p.scene;
  const double t_last = static_cast<double>(a.end) * scene.dt_s;
  if (scene.impact_log) folder.write(run_files::kImpacts, impacts_csv(traj.impacts(), t_last));
  if (scene.energy_balance) folder.write(run_files::kEnergy, energy_csv(traj.indicators(), a.end, scene.dt_s));
  if (scene.compactness_log) folder.write(run_files::kCompactness, compactness_csv(traj.indicators(), a.end, scene.dt_s));
  std::vector<std::pair<double, std::string>> series;  // (simulated time [s], .vtp file relative to snapshots/)
  for (long st : snapshot_steps_written(p, a.end)) {
    if (st > a.end || !traj.snapshots().count(st)) continue;
    std::vector<double> alpha;
    if (rr) alpha = rr->alphas(static_cast<double>(st) * scene.dt_s);  // Eq. (2) per particle
    const SnapshotRecord& snap = traj.snapshots().at(st);
    if (series.empty()) ensure_writable_dir(folder.dir() / run_files::kSnapshotDir);
    folder.write(run_files::snapshot(st), vtk_snapshot(scene, snap, rr ? &alpha : nullptr));
    folder.write(run_files::snapshot_xml(st), vtp_snapshot(scene, snap, rr ? &alpha : nullptr));
    series.emplace_back(snap.t_s, fs::path(run_files::snapshot_xml(st)).filename().string());
  }
  if (!series.empty()) folder.write(run_files::kSnapshotSeries, pvd_collection(series));
  if (!scene.histogram_times_s.empty()) {
    std::vector<Histogram> hists;
    for (long st : p.histogram_steps)
      if (st <= a.end && traj.snapshots().count(st))
        hists.push_back(x_histogram(scene, traj.snapshots().at(st), scene.histogram_bin_m));
    folder.write(run_files::kHistograms, histograms_csv(hists, scene.particle_count));
  }
}

namespace {

// What ended a reaction run, in words that say what happened (docs/outputs.md "Output files (`out/<scene>/`)"): it never
// ignited; complete (alpha_cum reached 1 - 1e-6, or the reaction stopped once no particle was left inside
// its window, most of the powder converted); died out (fewer than kDiesOutBelowIgnited particles ignited);
// or the horizon came first.
std::string reaction_end_reason(const RunPlan& p, const Advance& a, const ReactionResult& rr, const AlphaCumCurve& c,
                                bool all_ignited) {
  if (!rr.ignited())
    return "no ball-base impact compressed a particle after relaxation (t >= " + fmt_sig(p.params.t_relax_s, 4) +
           " s): the reaction never ignited";
  char ac[32];
  std::snprintf(ac, sizeof ac, "%.3f", c.final_alpha_cum);
  const int n = rr.ignited_count(), never = p.scene.particle_count - n;
  if (c.t_complete_s >= 0) return "complete: alpha_cum reached 1 - 1e-6";
  if (all_ignited) return std::string("horizon reached: every particle ignited, alpha_cum ") + ac + " (below 1 - 1e-6)";
  if (a.reaction_end >= 0 && a.reaction_end <= a.end) {
    if (dies_out(n))
      return "died out after " + std::to_string(n) + (n == 1 ? " ignition" : " ignitions") + ": no reacting particle inside its window (alpha_cum " + ac + ")";
    return std::string("complete: alpha_cum ") + ac + "; it stopped with " + std::to_string(never) +
           (never == 1 ? " particle" : " particles") + " never ignited (no reacting particle inside its window)";
  }
  return std::string("horizon reached: alpha_cum ") + ac + ", " + std::to_string(n) + " of " + std::to_string(p.scene.particle_count) +
         " particles ignited (a longer [reaction] max_time_s, or millviz run --t-end, continues it)";
}

}  // namespace

ReactionOutputs write_reaction_outputs(const RunPlan& p, const Advance& a, const ReactionResult& rr, RunFolder& folder) {
  ReactionOutputs o;
  // alpha_cum on a uniform grid up to completion (closed form past the end of the mechanics) or the horizon
  const bool all = rr.ignited_count() == p.scene.particle_count;
  const double t_last = static_cast<double>(a.end) * p.scene.dt_s;
  o.curve = alpha_cum_curve(rr, p.scene.alpha_cum_interval_s, all ? p.t_end_s : t_last);
  folder.write(run_files::kAlphaCum, alpha_cum_csv(o.curve));
  folder.write(run_files::kIgnition, ignition_csv(rr));
  o.end_reason = reaction_end_reason(p, a, rr, o.curve, all);
  if (!rr.ignited()) o.status = kNoIgnition;
  const auto& ig = rr.first;
  auto& rj = o.json;
  rj["ignition"] = {{"particle", ig.particle}, {"t_s", ig.t_s}, {"wall", ig.wall >= 0 ? wall_name(ig.wall) : "none"},
                    {"impact_speed_m_s", ig.impact_speed_m_s}, {"candidates", ig.candidates}};
  rj["ignited"] = rr.ignited_count();
  rj["alpha_cum_final"] = o.curve.final_alpha_cum;
  auto opt = [](double v) { return v >= 0 ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  rj["t_alpha_cum_0.1_s"] = opt(o.curve.t01_s);
  rj["t_alpha_cum_0.5_s"] = opt(o.curve.t05_s);
  rj["t_alpha_cum_0.9_s"] = opt(o.curve.t09_s);
  rj["t_complete_s"] = opt(o.curve.t_complete_s);
  rj["mechanics_stopped_at_s"] = a.reaction_end >= 0 && a.reaction_end <= a.end
                                     ? nlohmann::ordered_json(static_cast<double>(a.reaction_end) * p.scene.dt_s)
                                     : nlohmann::ordered_json(nullptr);
  rj["computed_by"] = "replay over the proximity log (docs/outputs.md \"Trajectory cache, reaction replay and resumption\")";
  rj["replay_ms"] = a.replay_ms;
  return o;
}

nlohmann::ordered_json write_images(const RunRequest& req, const RunPlan& p, const Trajectory& traj, const Advance& a,
                                    const ReactionResult* rr, long cached_steps, VideoPipe* video, RunFolder& folder) {
  nlohmann::ordered_json vj;
  if (!p.still_steps.empty()) {
    std::vector<FrameRecord> stills;
    for (long st : p.still_steps)
      if (auto it = traj.frames().find(st); it != traj.frames().end()) stills.push_back(it->second);
    DrawTimes d;
    for (auto& n : write_stills(p.scene, stills, rr, folder.dir(), &d)) folder.record(n);
    vj["stills"] = {{"frames", d.frames}, {"gl", d.gl}, {"render_ms_per_frame", d.render_ms_per_frame},
                    {"png_ms_per_frame", d.png_ms_per_frame}};
  }
  if (req.video && video) {
    const std::string name = run_files::video(p.scene.name);
    const auto t0v = Clock::now();
    DrawTimes d = video->finish();  // the frames were drawn beside the simulation
    folder.record(name);
    const char* src = cached_steps >= a.end ? "cached trajectory (not re-simulated)"
                                            : (cached_steps > 0 ? "cached trajectory, extended by this run" : "recorded by this run");
    vj["video"] = {{"file", name}, {"frames", d.frames}, {"frame_interval_s", p.frame_every * p.scene.dt_s},
                   {"frame_rate_hz", p.scene.frame_rate_hz}, {"duration_s", double(d.frames) / p.scene.frame_rate_hz},
                   {"frames_source", src}, {"gl", d.gl}, {"render_ms_per_frame", d.render_ms_per_frame},
                   {"encode_ms_per_frame", d.encode_ms_per_frame}, {"wall_time_s", seconds_since(t0v)}};
  }
  return vj;
}

namespace {

nlohmann::json parameters_json(const Scene& s) {
  nlohmann::json p = nlohmann::json::array();
  for (auto& r : resolved_parameters(s)) p.push_back({{"key", r.key}, {"value", r.value}, {"unit", r.unit}});
  return p;
}

const IndicatorRow* last_row_at(const Trajectory& traj, long end) {  // the last indicator row at or before the end
  const IndicatorRow* row = nullptr;
  for (const auto& r : traj.indicators())
    if (r.step <= end) row = &r;
  return row;
}

nlohmann::ordered_json trajectory_json(const ManifestInputs& in) {
  const long simulated_now = in.traj.steps() - in.cached_steps;
  nlohmann::ordered_json tj;
  tj["source"] = in.cached_steps == 0 ? "simulated by this run"
                                      : (in.traj.steps() > in.cached_steps ? in.found.source + ", extended by this run" : in.found.source);
  tj["file"] = in.req.store && in.req.store->enabled() ? in.found.file.string() : std::string("none (--no-cache)");
  if (!in.found.note.empty()) tj["note"] = in.found.note;
  tj["steps_recorded"] = in.traj.steps();
  tj["steps_simulated_by_this_run"] = simulated_now;
  tj["dem_wall_time_s"] = in.adv.dem_wall_s;
  tj["proximity_thresholds_m"] = in.traj.needs().thresholds_m;
  tj["proximity_start_step"] = in.traj.proximity_start_step();
  tj["proximity_intervals"] = in.traj.proximity_intervals();
  return tj;
}

nlohmann::ordered_json indicators_json(const ManifestInputs& in, const IndicatorRow* row) {
  const Scene& scene = in.plan.scene;
  nlohmann::ordered_json ei;
  if (scene.energy_balance && row) {
    ei["energy_balance_residual_J"] = row->max_abs_residual_j;
    ei["energy_dissipated_J"] = row->dissipated_j;
    ei["energy_balance_residual_rel"] = row->dissipated_j > 0 ? row->max_abs_residual_j / row->dissipated_j : 0.0;
  } else {
    ei["energy_balance_residual_J"] = nullptr;
  }
  nlohmann::ordered_json mo, w0;
  for (int c = 0; c < kPairClassCount; ++c) mo[pair_class_name(static_cast<PairClass>(c))] = row ? row->max_overlap[c] : 0.0;
  ei["max_overlap_ratio"] = mo;
  ei["indicator_interval_s"] = in.traj.indicator_every() * scene.dt_s;
  for (const auto& r : stability_report(scene, false))
    w0[pair_class_name(r.cls)] = {{"omega0_dt", r.analysis.omega0_dt}, {"scheme", r.scheme}};
  ei["contact_classes"] = w0;
  return ei;
}

}  // namespace

std::vector<std::string> run_warnings(const Simulation& sim) {
  std::vector<std::string> w;
  // A wall overlap beyond 2 diameters: more than a particle crushed between ball and base reaches in any
  // Table 1 run (design reading, 16 seeds: at most 1.75 d, at 21.6 Hz; about 1.4 d at 14.6 Hz, docs/model.md
  // "Walls"), so the load of the pile itself has pushed a centre that far past the wall. The signed
  // distance still pushes it back (nothing is lost), but positions at that wall are not physical.
  constexpr double kWarnOverlap = 2.0;  // [diameters]
  for (PairClass c : {PairClass::ParticleWall, PairClass::BallWall}) {
    const double o = sim.max_overlap_ratio()[static_cast<int>(c)];  // [diameters] over the whole run
    if (o > kWarnOverlap)
      w.push_back(std::string(pair_class_name(c)) + " overlap up to " + fmt_sig(o, 3) +
                  " diameters (more than a particle crushed by the ball reaches in Table 1's runs): the contacts are too soft for this "
                  "acceleration and positions at the walls are not physical there (docs/accuracy.md)");
  }
  return w;
}

nlohmann::ordered_json manifest_json(const ManifestInputs& in, const std::vector<std::string>& outputs) {
  const Scene& scene = in.plan.scene;
  const long end = in.adv.end;
  const double t_last = static_cast<double>(end) * scene.dt_s;
  nlohmann::ordered_json m;
  m["version"] = MILLVIZ_VERSION;
  m["git_revision"] = MILLVIZ_GIT_REVISION;
  m["scene"] = scene.name;
  m["scene_source"] = scene.source;
  m["parameters"] = parameters_json(scene);
  m["input_hash"] = full_input_hash(scene);
  m["mechanical_input_hash"] = mechanical_input_hash(scene);
  m["steps"] = end;
  m["simulated_time_s"] = t_last;
  m["wall_time_s"] = seconds_since(in.t_start);
  const long simulated_now = in.traj.steps() - in.cached_steps;
  m["particle_steps_per_s"] =
      in.adv.dem_wall_s > 0 && simulated_now > 0 ? (scene.particle_count + 1.0) * simulated_now / in.adv.dem_wall_s : 0.0;
  m["threads"] = in.req.threads;
  m["threads_before_log"] = in.adv.threads_before_log;  // engine threads until the proximity log started
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  m["peak_memory_bytes"] = static_cast<long>(ru.ru_maxrss) * 1024;  // of the whole process so far
  m["end_reason"] = in.end_reason;
  if (!in.adv.failure.empty()) m["failure"] = in.adv.failure;
  m["trajectory"] = trajectory_json(in);
  const IndicatorRow* row = last_row_at(in.traj, end);
  m["error_indicators"] = indicators_json(in, row);
  if (in.reaction) m["reaction"] = *in.reaction;
  if (in.images && !in.images->empty()) m["images"] = *in.images;
  m["neighbour_builds"] = row ? row->neighbour_builds : 0;
  long n_impacts = 0;
  for (const auto& im : in.traj.impacts()) n_impacts += im.t_end_s <= t_last;
  m["impacts"] = n_impacts;
  m["notes"] = in.traj.simulation().notes();
  m["warnings"] = run_warnings(in.traj.simulation());
  m["outputs"] = outputs;
  return m;
}

}  // namespace millviz
