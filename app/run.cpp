#include "run.h"
#include "constants.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <fstream>
#include <set>
#include <sstream>

#include "figures.h"
#include "frames.h"
#include <map>
#include "io.h"
#include "kinematics.h"
#include "observers.h"
#include "reaction.h"
#include "replay.h"
#include "simulation.h"
#include "trajectory.h"
#include "hash.h"

#include "git_revision.h"
#ifndef MILLVIZ_VERSION
#define MILLVIZ_VERSION "0.0.0"
#endif

namespace millviz {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Progress line on stderr, refreshed at most every 0.5 s, only on a terminal.
class Progress {
 public:
  Progress(bool enabled, long total_steps, double dt)
      : on_(enabled && isatty(STDERR_FILENO)), total_(total_steps), dt_(dt), t0_(Clock::now()), last_(t0_) {}
  void update(long step) {
    if (!on_) return;
    auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < 0.5 && step < total_) return;
    last_ = now;
    const double el = seconds_since(t0_);
    const double rate = el > 0 ? step / el : 0;
    const double eta = rate > 0 ? (total_ - step) / rate : 0;
    std::fprintf(stderr, "\r  t = %.4f / %.4f s   %.0f steps/s   ETA %.0f s   ", step * dt_, total_ * dt_, rate, eta);
    std::fflush(stderr);
  }
  void done() {
    if (on_) std::fprintf(stderr, "\n");
  }

 private:
  bool on_;
  long total_;
  double dt_;
  Clock::time_point t0_, last_;
};

nlohmann::json parameters_json(const Scene& s) {
  nlohmann::json p = nlohmann::json::array();
  for (auto& r : resolved_parameters(s)) p.push_back({{"key", r.key}, {"value", r.value}, {"unit", r.unit}});
  return p;
}

}  // namespace

namespace {

// Proximity thresholds recorded by default: every d_ig of the embedded scenes that share this scene's
// trajectory, and the scene's own (README "Trajectory cache").
std::vector<double> shared_thresholds(const Scene& scene) {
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

// SHA-256 of this executable: the determinism contract is "same scene, same seed, same binary", so a
// cached trajectory is reused only by the binary that recorded it.
const std::string& binary_digest() {
  static const std::string d = [] {
    std::ifstream in("/proc/self/exe", std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return sha256_hex(ss.str());
  }();
  return d;
}

// Cache file of a trajectory: mechanical inputs, the impact gap (it defines the ignition candidates) and
// the binary.
fs::path cache_file(const Scene& s) {
  const std::string key =
      sha256_hex(mechanical_input_hash(s) + "|impact_gap_m=" + fmt(s.impact_gap_m) + "|binary=" + binary_digest());
  return trajectory_cache_dir() / (key.substr(0, 24) + ".traj");
}

// Trajectories kept in memory between the runs of one command (table1, figures).
std::map<std::string, std::unique_ptr<Trajectory>>& held_trajectories() {
  static std::map<std::string, std::unique_ptr<Trajectory>> m;
  return m;
}

TrajectoryNeeds merged(TrajectoryNeeds a, const TrajectoryNeeds& b) {
  a.energy = a.energy || b.energy;
  if (a.thresholds_m.empty()) a.t_relax_s = b.t_relax_s;
  else if (!b.thresholds_m.empty()) a.t_relax_s = std::min(a.t_relax_s, b.t_relax_s);
  a.thresholds_m.insert(a.thresholds_m.end(), b.thresholds_m.begin(), b.thresholds_m.end());
  a.snapshot_steps.insert(a.snapshot_steps.end(), b.snapshot_steps.begin(), b.snapshot_steps.end());
  a.frame_steps.insert(a.frame_steps.end(), b.frame_steps.begin(), b.frame_steps.end());
  if (b.frame_every > 0) a.frame_every = b.frame_every;
  return a;
}

}  // namespace

RunSummary run_scene(const RunRequest& req) {
  RunSummary sum;
  const auto t_start = Clock::now();
  Scene scene = load_scene(req.scene_arg);
  sum.scene = scene.name;
  const bool with_reaction = scene.reaction_enabled;
  // Horizon: --t-end if given; else the reaction's max_time_s (the run stops earlier once alpha_cum
  // reaches 1 - 1e-6 or the reaction dies out), or t_end_s for a mechanics-only scene.
  const double t_end = req.t_end_s >= 0 ? req.t_end_s : (with_reaction ? scene.max_time_s : scene.t_end_s);
  if (!std::isfinite(t_end) || t_end > 1e4)
    throw SceneError("--t-end " + fmt(t_end) + " is out of range; accepted range: 0 <= value <= 10000 [s]");
  require_stable(scene);
  const fs::path out = req.out_dir.empty() ? fs::path("out") / scene.name : req.out_dir;
  ensure_writable_dir(out);
  if (!scene.snapshot_times_s.empty()) ensure_writable_dir(out / "snapshots");
  const double dt = scene.dt_s;
  auto t_of = [&](long st) { return static_cast<double>(st) * dt; };
  const long total = std::lround(t_end / dt);
  for (double t : req.still_times_s)
    if (t > t_end + 0.5 * dt)
      throw SceneError("--at " + fmt(t) + " is beyond the run's horizon " + fmt(t_end) +
                       " s; accepted range: 0 <= value <= " + fmt(t_end) + " [s]");

  // What the outputs need of the mechanics.
  const ReactionParams params = ReactionParams::from(scene);
  const auto snap_steps = steps_for_times(scene.snapshot_times_s, dt);
  const auto hist_steps = steps_for_times(scene.histogram_times_s, dt);
  const auto still_steps = steps_for_times(req.still_times_s, dt);
  const long frame_every = std::max(1L, std::lround(scene.frame_interval_s / dt));
  TrajectoryNeeds needs;
  needs.energy = scene.energy_balance;
  if (with_reaction) {
    needs.thresholds_m = req.thresholds_m.empty() ? shared_thresholds(scene) : req.thresholds_m;
    needs.thresholds_m.push_back(scene.ignition_gap_m);
    needs.t_relax_s = params.t_relax_s;
  }
  needs.frame_every = req.video ? frame_every : 0;
  needs.frame_steps = still_steps;
  needs.snapshot_steps = snap_steps;
  needs.snapshot_steps.insert(needs.snapshot_steps.end(), hist_steps.begin(), hist_steps.end());
  long last_output_step = 0;  // snapshots, histograms and stills must be reached
  for (const auto* v : {&snap_steps, &hist_steps, &still_steps})
    for (long st : *v)
      if (st <= total) last_output_step = std::max(last_output_step, st);

  // The trajectory: from the cache (or this run's checkpoint) when it serves, else a new one.
  const bool use_cache = !req.no_cache;
  const fs::path store = use_cache ? cache_file(scene) : out / "checkpoint.traj";
  if (use_cache) ensure_writable_dir(store.parent_path());
  std::unique_ptr<Trajectory> traj;
  std::string source = "simulated by this run", cache_note;
  // Reuse a trajectory this process already holds (table1, figures), else the file, when it serves.
  auto adopt = [&](std::unique_ptr<Trajectory> t, const std::string& src) {
    std::string why;
    if (t->serves(needs, &why)) {
      traj = std::move(t);
      traj->add_future_needs(needs);
      source = src;
    } else {
      cache_note = "cached trajectory " + store.string() + " not used: " + why + "; re-simulated";
      needs = merged(t->needs(), needs);
    }
  };
  auto& held = held_trajectories();
  const bool reuse = req.inject_nonfinite_s < 0;  // a fault is injected into a fresh simulation only
  if (auto it = held.find(store.string()); reuse && use_cache && it != held.end()) {
    auto t = std::move(it->second);
    held.erase(it);
    adopt(std::move(t), "cache");
  } else if (reuse && fs::exists(store)) {
    try {
      adopt(Trajectory::load(store, scene, req.threads), use_cache ? "cache" : "checkpoint");
    } catch (const CorruptFileError& e) {
      cache_note = std::string(e.what()) + "; re-simulated";
      std::cerr << "millviz: " << cache_note << "\n";
    }
  }
  if (!traj) traj = std::make_unique<Trajectory>(scene, needs, req.threads);
  const long cached_steps = traj->steps();
  if (req.inject_nonfinite_s >= 0) traj->inject_nonfinite(std::lround(req.inject_nonfinite_s / dt), scene.particle_count / 2);

  Progress progress(req.progress, total, dt);
  const auto t0 = Clock::now();
  auto last_save = Clock::now();
  double replay_ms = 0;
  int status = kOk;
  std::string failure;
  ReplayOutcome rep;
  long end = -1;          // the run's last step (outputs are cut there)
  long reaction_end = -1;  // where the online run's mechanics would stop for the reaction
  const long chunk = std::max(1L, std::lround(0.02 / dt));
  bool extended = false;
  for (;;) {
    // Decide the end from what is recorded; extend the trajectory while it is undecided.
    if (with_reaction) {
      const auto r0 = Clock::now();
      rep = replay_reaction(*traj, params, dt, scene.seed, total);
      replay_ms += std::chrono::duration<double, std::milli>(Clock::now() - r0).count();
      if (!rep.log_sufficient) throw std::logic_error("proximity log starts after the first ignition");
      reaction_end = rep.end_step;
    }
    long e = -1;
    if (!with_reaction) {
      e = total;
    } else if (reaction_end >= 0) {
      e = reaction_end;
      if (req.video) {  // frames go on until every ignited particle has alpha >= 0.99
        double last = 0;
        for (int id : rep.result.order) last = std::max(last, rep.result.t_ig[id]);
        const double until = last + jmak_time(params.k_per_s, params.n, 0.99);
        e = std::max(e, static_cast<long>(std::ceil(until / dt)));
      }
    }
    if (e >= 0) e = std::min(total, std::max(e, last_output_step));
    if (e < 0 && traj->steps() >= total) e = total;
    if (e >= 0 && e <= traj->steps()) {
      end = e;
      break;
    }
    // chunks of 0.02 s, growing with the trajectory (an eighth of it), so that replays stay few
    const long target = std::min(total, std::max(traj->steps() + std::max(chunk, traj->steps() / 8), e));
    try {
      traj->extend(target, [&](long st) { progress.update(st); });
      extended = true;
    } catch (const NonFiniteError& ex) {
      failure = ex.what();
      status = kNonFinite;
      end = traj->steps();
      break;
    }
    const double since = std::chrono::duration<double>(Clock::now() - last_save).count();
    if (req.checkpoint_every_s >= 0 && since >= req.checkpoint_every_s) {
      traj->save(store);  // a kill after this resumes from here
      last_save = Clock::now();
    }
  }
  progress.done();
  const double dem_wall = seconds_since(t0);
  if (status == kOk && extended && use_cache) traj->save(store);
  if (status == kOk && !use_cache && fs::exists(store)) fs::remove(store);
  const fs::path inspect = out / "nonfinite-checkpoint.traj";
  if (status != kOk) traj->save(inspect);  // for inspection (Trajectory::load); the cache keeps its last good state

  std::vector<std::string> written;
  const double t_last = t_of(end);
  if (scene.impact_log) {
    write_file_atomic(out / "impacts.csv", traj->impact_log().csv_until(t_last));
    written.push_back("impacts.csv");
  }
  const IndicatorRow* row = nullptr;  // the last indicator row at or before the end
  for (const auto& r : traj->indicators())
    if (r.step <= end) row = &r;
  if (scene.energy_balance) {
    std::ostringstream e;
    e << "t_s,kinetic_J,spring_J,work_fictitious_J,dissipated_J,residual_J\n";
    for (const auto& r : traj->indicators()) {
      if (r.step > end) break;
      e << fmt(t_of(r.step)) << ',' << fmt(r.kinetic_j) << ',' << fmt(r.spring_j) << ',' << fmt(r.work_fictitious_j)
        << ',' << fmt(r.dissipated_j) << ',' << fmt(r.residual_j) << '\n';
    }
    write_file_atomic(out / "energy.csv", e.str());
    written.push_back("energy.csv");
  }
  const ReactionResult* rr = with_reaction && status == kOk ? &rep.result : nullptr;
  for (long st : snap_steps) {
    if (st > end || !traj->snapshots().count(st)) continue;
    char name[64];
    std::snprintf(name, sizeof name, "snap_%09ld.vtk", st);
    std::vector<double> alpha;
    if (rr) alpha = rr->alphas(t_of(st));
    write_file_atomic(out / "snapshots" / name, vtk_snapshot(scene, traj->snapshots().at(st), rr ? &alpha : nullptr));
    written.push_back(std::string("snapshots/") + name);
  }
  if (!scene.histogram_times_s.empty()) {
    std::vector<Histogram> hists;
    for (long st : hist_steps)
      if (st <= end && traj->snapshots().count(st)) hists.push_back(x_histogram(scene, traj->snapshots().at(st), scene.histogram_bin_m));
    write_file_atomic(out / "x_histograms.csv", histograms_csv(hists, scene.particle_count));
    written.push_back("x_histograms.csv");
  }

  std::string end_reason = status == kOk ? "t_end reached" : "non-finite state";
  nlohmann::ordered_json rj;
  int reaction_status = kOk;
  if (rr) {
    const double target = 1.0 - 1e-6;  // alpha_cum at which a reaction run is complete
    // alpha_cum on a uniform grid up to completion (closed form past the end of the mechanics) or the horizon
    const double dtg = scene.alpha_cum_interval_s;
    const bool all = rr->ignited_count() == scene.particle_count;
    const double t_stop = all ? t_end : t_last;
    std::ostringstream a;
    a << "t_s,alpha_cum,n_ignited\n";
    std::vector<double> sorted_tig;  // ignition order is time order
    for (int id : rr->order) sorted_tig.push_back(rr->t_ig[id]);
    double t_done = -1, t01 = -1, t05 = -1, t09 = -1, last = 0;
    for (long k = 0;; ++k) {
      const double t = k * dtg;
      if (t > t_stop + 1e-12) break;
      const double ac = rr->alpha_cum(t);
      const long nig = std::upper_bound(sorted_tig.begin(), sorted_tig.end(), t) - sorted_tig.begin();
      a << fmt(t) << ',' << fmt(ac) << ',' << nig << '\n';
      if (t01 < 0 && ac >= 0.1) t01 = t;
      if (t05 < 0 && ac >= 0.5) t05 = t;
      if (t09 < 0 && ac >= 0.9) t09 = t;
      last = ac;
      if (ac >= target) {
        t_done = t;
        break;
      }
    }
    write_file_atomic(out / "alpha_cum.csv", a.str());
    write_file_atomic(out / "ignition.csv", rr->ignition_csv());
    written.push_back("alpha_cum.csv");
    written.push_back("ignition.csv");
    const auto& ig = rr->first;
    if (!rr->ignited()) {
      end_reason = "no ball-base impact compressed a particle after relaxation (t >= " + fmt(params.t_relax_s) +
                   " s): the reaction never ignited";
      reaction_status = kNoIgnition;
    } else if (t_done >= 0) {
      end_reason = "alpha_cum reached 1 - 1e-6";
    } else if (all) {
      end_reason = "horizon reached before alpha_cum reached 1 - 1e-6 (every particle ignited)";
    } else if (reaction_end >= 0 && reaction_end <= end) {
      end_reason = "reaction extinguished: no reacting particle inside its window, " +
                   std::to_string(scene.particle_count - rr->ignited_count()) + " particles never ignited";
    } else {
      end_reason = "horizon reached before alpha_cum reached 1 - 1e-6 (" + std::to_string(rr->ignited_count()) +
                   " of " + std::to_string(scene.particle_count) + " particles ignited; a longer [reaction] max_time_s or --t-end continues it)";
    }
    rj["ignition"] = {{"particle", ig.particle}, {"t_s", ig.t_s}, {"wall", ig.wall >= 0 ? wall_name(ig.wall) : "none"},
                      {"impact_speed_m_s", ig.impact_speed_m_s}, {"candidates", ig.candidates}};
    rj["ignited"] = rr->ignited_count();
    rj["alpha_cum_final"] = last;
    auto opt = [](double v) { return v >= 0 ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
    rj["t_alpha_cum_0.1_s"] = opt(t01);
    rj["t_alpha_cum_0.5_s"] = opt(t05);
    rj["t_alpha_cum_0.9_s"] = opt(t09);
    rj["t_complete_s"] = opt(t_done);
    rj["mechanics_stopped_at_s"] = reaction_end >= 0 && reaction_end <= end ? nlohmann::ordered_json(t_of(reaction_end)) : nlohmann::ordered_json(nullptr);
    rj["computed_by"] = "replay over the proximity log (README \"Reaction replay\")";
    rj["replay_ms"] = replay_ms;
    sum.t01 = t01, sum.t05 = t05, sum.t09 = t09, sum.alpha_cum_final = last, sum.ignited = rr->ignited_count();
  }

  nlohmann::ordered_json vj;
  if (status == kOk && (req.video || !still_steps.empty())) {
    if (!still_steps.empty()) {
      std::vector<FrameRecord> stills;
      for (long st : still_steps)
        if (auto it = traj->frames().find(st); it != traj->frames().end()) stills.push_back(it->second);
      DrawTimes d;
      for (auto& n : write_stills(scene, stills, rr, out, &d)) written.push_back(n);
      vj["stills"] = {{"frames", d.frames}, {"render_ms_per_frame", d.render_ms_per_frame},
                      {"png_ms_per_frame", d.png_ms_per_frame}};
    }
    if (req.video) {
      std::vector<FrameRecord> frames;
      for (const auto& [st, f] : traj->frames())
        if (st <= end && st % frame_every == 0) frames.push_back(f);
      const std::string name = scene.name + ".mp4";
      const auto t0v = Clock::now();
      DrawTimes d = write_video(scene, frames, rr, out / name, req.progress);
      written.push_back(name);
      vj["video"] = {{"file", name}, {"frames", d.frames}, {"frame_interval_s", frame_every * dt},
                     {"frame_rate_hz", scene.frame_rate_hz}, {"duration_s", double(d.frames) / scene.frame_rate_hz},
                     {"frames_source", cached_steps >= end ? "cached trajectory (not re-simulated)"
                                                           : (cached_steps > 0 ? "cached trajectory, extended by this run" : "recorded by this run")},
                     {"render_ms_per_frame", d.render_ms_per_frame}, {"encode_ms_per_frame", d.encode_ms_per_frame},
                     {"wall_time_s", seconds_since(t0v)}};
    }
  }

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
  m["wall_time_s"] = seconds_since(t_start);
  const long simulated_now = traj->steps() - cached_steps;
  m["particle_steps_per_s"] = dem_wall > 0 && simulated_now > 0 ? (scene.particle_count + 1.0) * simulated_now / dem_wall : 0.0;
  m["threads"] = req.threads;
  {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    m["peak_memory_bytes"] = static_cast<long>(ru.ru_maxrss) * 1024;  // of the whole process so far
  }
  m["end_reason"] = end_reason;
  if (!failure.empty()) m["failure"] = failure;
  nlohmann::ordered_json tj;
  tj["source"] = cached_steps == 0 ? "simulated by this run"
                                   : (traj->steps() > cached_steps ? source + ", extended by this run" : source);
  tj["file"] = use_cache ? store.string() : std::string("none (--no-cache)");
  if (!cache_note.empty()) tj["note"] = cache_note;
  tj["steps_recorded"] = traj->steps();
  tj["steps_simulated_by_this_run"] = simulated_now;
  tj["dem_wall_time_s"] = dem_wall;
  tj["proximity_thresholds_m"] = traj->needs().thresholds_m;
  tj["proximity_start_step"] = traj->proximity_start_step();
  tj["proximity_intervals"] = traj->proximity_intervals();
  m["trajectory"] = tj;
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
  ei["indicator_interval_s"] = traj->indicator_every() * dt;
  for (const auto& r : stability_report(scene, false))
    w0[pair_class_name(r.cls)] = {{"omega0_dt", r.analysis.omega0_dt}, {"scheme", r.scheme}};
  ei["contact_classes"] = w0;
  m["error_indicators"] = ei;
  if (rr) m["reaction"] = rj;
  if (!vj.empty()) m["images"] = vj;
  m["neighbour_builds"] = row ? row->neighbour_builds : 0;
  long n_impacts = 0;
  for (const auto& im : traj->impacts()) n_impacts += im.t_end_s <= t_last;
  m["impacts"] = n_impacts;
  m["notes"] = traj->simulation().notes();
  written.push_back("manifest.json");
  m["outputs"] = written;
  write_file_atomic(out / "manifest.json", m.dump(2) + "\n");
  if (status != kOk)
    std::cerr << "millviz: " << failure << "\n  outputs written so far are in " << out.string()
              << "\n  the state at that step is saved for inspection in " << inspect.string() << "\n";
  if (reaction_status != kOk) {
    std::cerr << "millviz: " << end_reason << "\n";
    status = reaction_status;
  } else if (rr && req.verbose) {
    std::cout << end_reason << "\n";
  }
  if (status == kOk && use_cache && req.keep_trajectory) held[store.string()] = std::move(traj);
  sum.wall_s = seconds_since(t_start);
  sum.status = status;
  sum.end_reason = end_reason;
  sum.source = tj["source"];
  if (req.verbose)
    std::cout << "wrote " << out.string() << "/ (" << written.size() << " files): " << end << " steps, " << fmt(t_last)
              << " s simulated; trajectory: " << sum.source << "; " << fmt(std::round(sum.wall_s * 100) / 100) << " s\n";
  return sum;
}

int run_command(const RunRequest& req) { return run_scene(req).status; }

int check_command(const std::string& scene_arg, double dt_override) {
  Scene s = load_scene(scene_arg);
  if (dt_override > 0) s.dt_s = dt_override;
  std::printf("scene %s (%s)\n  dt = %g s, wall scheme = %s, contact end = %s, reading = %s\n", s.name.c_str(),
              s.source.c_str(), s.dt_s, wall_scheme_name(s.wall_scheme),
              s.contact_end == ContactEnd::ZeroOverlap ? "zero overlap" : "no attraction", s.reading.c_str());
  std::printf("\n%-18s %10s %10s %10s %10s %8s %7s %9s %8s %9s %9s %-8s %6s %12s %8s %9s\n", "class", "kappa",
              "gamma", "m_eff", "omega0", "zeta", "e", "t_c", "w0*dt", "g*dt/m", "set", "scheme", "stable",
              "dt_max_expl", "e(dt)", "t_c(dt)");
  std::printf("%-18s %10s %10s %10s %10s %8s %7s %9s %8s %9s %9s %-8s %6s %12s %8s %9s\n", "", "[kg/s^2]", "[kg/s]",
              "[kg]", "[rad/s]", "[-]", "[-]", "[s]", "[-]", "[-]", "", "", "", "[s]", "[-]", "[s]");
  bool all_stable = true;
  for (const auto& r : stability_report(s)) {
    const auto& a = r.analysis;
    all_stable &= r.stable;
    std::printf("%-18s %10.4g %10.4g %10.4g %10.4g %8.4g %7.4f %9.3g %8.3g %9.3g %9s %-8s %6s %12.3g ",
                pair_class_name(r.cls), a.kappa, a.gamma, a.m_eff, a.omega0, a.zeta, a.restitution, a.contact_time,
                a.omega0_dt, a.gamma_dt_m, s.pair_set_name[int(r.cls)].c_str(), r.scheme.c_str(),
                r.stable ? "yes" : "NO", a.explicit_dt_max);
    if (r.stable) std::printf("%8.4f %9.3g\n", r.at_dt.restitution, r.at_dt.contact_time);
    else std::printf("%8s %9s\n", "-", "-");
  }
  const double vp = kPi / 6 * std::pow(s.particle_diameter_m, 3), vb = kPi / 6 * std::pow(s.ball_diameter_m, 3);
  std::printf("\nimplied densities: powder %.4g kg/m^3, ball %.4g kg/m^3 (mass and diameter are independent inputs)\n",
              s.particle_mass_kg / vp, s.ball_mass_kg / vb);
  const auto mp = vial_motion_params(s);
  const double w = 2 * kPi * s.frequency_hz;
  std::printf("vial: peak centre acceleration %.4g m/s^2 = %.3g g (sampled; L theta0 w^2 = %.4g m/s^2), "
              "stroke 2 L sin(theta0) = %.4g m, peak speed L theta0 w = %.4g m/s\n",
              peak_centre_acceleration(mp), peak_centre_acceleration(mp) / kStandardGravity_m_s2,
              s.arm_length_m * s.theta0_rad * w * w, 2 * s.arm_length_m * std::sin(s.theta0_rad),
              s.arm_length_m * s.theta0_rad * w);
  std::printf("e(dt), t_c(dt): restitution and contact time of one isolated collision with the scheme in use at this dt\n");
  if (!all_stable) {
    try {
      require_stable(s);
    } catch (const UnstableSchemeError& e) {
      std::fprintf(stderr, "millviz: %s\n", e.what());
    }
    return kRefused;
  }
  std::printf("stable: yes\n");
  return kOk;
}

namespace {
// Runs of one trajectory together, the slowest reaction (longest horizon) first, so that the later runs of
// that trajectory only replay on it.
std::vector<std::pair<std::string, Scene>> sharing_order(const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, Scene>> runs;
  for (const auto& n : names) runs.emplace_back(n, load_scene(n));
  std::stable_sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) {
    if (a.second.frequency_hz != b.second.frequency_hz) return a.second.frequency_hz < b.second.frequency_hz;
    return a.second.rate_constant_per_s < b.second.rate_constant_per_s;
  });
  return runs;
}
}  // namespace

int table1_command(int threads, const std::string& out_dir, bool no_cache) {
  // Sixteen runs over three trajectories (one per frequency). With --no-cache, a private cache folder under
  // the output folder still lets the runs of one frequency share their trajectory.
  const fs::path out = out_dir.empty() ? fs::path("out") : fs::path(out_dir);
  ensure_writable_dir(out);
  if (no_cache) {
    fs::remove_all(out / "table1-cache");
    setenv("MILLVIZ_CACHE_DIR", (out / "table1-cache").string().c_str(), 1);
  }
  std::vector<std::string> names;
  for (const auto& n : embedded_scene_names())
    if (n.rfind("run", 0) == 0) names.push_back(n);
  const auto runs = sharing_order(names);
  std::vector<RunSummary> sums;
  std::set<std::string> trajectories;
  const auto t0 = Clock::now();
  for (const auto& [n, s] : runs) {
    RunRequest r;
    r.scene_arg = n;
    r.threads = threads;
    r.out_dir = out / n;
    r.verbose = false;
    r.keep_trajectory = true;
    std::fprintf(stderr, "table1: %s (nu = %g Hz, k = %g 1/s, d_ig = %g m, alpha_min = %g)\n", n.c_str(),
                 s.frequency_hz, s.rate_constant_per_s, s.ignition_gap_m, s.alpha_min);
    sums.push_back(run_scene(r));
    trajectories.insert(mechanical_input_hash(s));
  }
  std::sort(sums.begin(), sums.end(), [](const auto& a, const auto& b) { return a.scene < b.scene; });
  std::ostringstream t;
  t << "run,nu_hz,k_per_s,d_ig_m,alpha_min,t_alpha_cum_0.1_s,t_alpha_cum_0.5_s,t_alpha_cum_0.9_s,alpha_cum_final,"
       "ignited,wall_time_s,trajectory,end_reason\n";
  std::printf("%-6s %6s %10s %8s %5s %9s %9s %9s %9s %8s %8s  %s\n", "run", "nu[Hz]", "k[1/s]", "d_ig[m]", "amin",
              "t0.1[s]", "t0.5[s]", "t0.9[s]", "a_final", "ignited", "wall[s]", "trajectory");
  auto cell = [](double v) { return v >= 0 ? fmt(v) : std::string(""); };
  for (const auto& r : sums) {
    const Scene s = load_scene(r.scene);
    auto col = [](double v) {
      char b[32];
      if (v >= 0) std::snprintf(b, sizeof b, "%9.4f", v);
      else std::snprintf(b, sizeof b, "%9s", "-");
      return std::string(b);
    };
    std::printf("%-6s %6.1f %10.4g %8.0e %5.2f %s %s %s %9.4f %8d %8.1f  %s\n", r.scene.c_str(), s.frequency_hz,
                s.rate_constant_per_s, s.ignition_gap_m, s.alpha_min, col(r.t01).c_str(), col(r.t05).c_str(),
                col(r.t09).c_str(), r.alpha_cum_final, r.ignited, r.wall_s, r.source.c_str());
    t << r.scene << ',' << fmt(s.frequency_hz) << ',' << fmt(s.rate_constant_per_s) << ',' << fmt(s.ignition_gap_m) << ','
      << fmt(s.alpha_min) << ',' << cell(r.t01) << ',' << cell(r.t05) << ',' << cell(r.t09) << ','
      << fmt(r.alpha_cum_final) << ',' << r.ignited << ',' << fmt(r.wall_s) << ",\"" << r.source << "\",\""
      << r.end_reason << "\"\n";
  }
  write_file_atomic(out / "table1.csv", t.str());
  std::printf("%zu runs from %zu trajectories in %.1f s; table in %s\n", sums.size(), trajectories.size(),
              seconds_since(t0), (out / "table1.csv").string().c_str());
  int worst = kOk;
  for (const auto& r : sums)
    if (r.status != kOk && r.status != kNoIgnition) worst = r.status;
  return worst;
}

int figures_command(const std::vector<std::string>& which, const std::string& out_dir, int threads) {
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
  const fs::path out = out_dir.empty() ? fs::path("out") / "figures" : fs::path(out_dir);
  ensure_writable_dir(out);
  // plan: only the runs the requested figures name, slowest reaction of each trajectory first
  std::set<std::string> names;
  for (const auto& r : figure_recipes())
    if (want.count(r.number)) names.insert(r.runs.begin(), r.runs.end());
  const auto runs = sharing_order(std::vector<std::string>(names.begin(), names.end()));
  const auto t0 = Clock::now();
  std::map<std::string, RunData> data;
  std::ostringstream runs_md;
  for (const auto& [n, s] : runs) {
    RunRequest r;
    r.scene_arg = n;
    r.threads = threads;
    r.out_dir = out / "runs" / n;
    r.verbose = false;
    r.keep_trajectory = true;
    std::fprintf(stderr, "figures: run %s\n", n.c_str());
    const RunSummary sum = run_scene(r);
    if (sum.status != kOk) throw std::runtime_error("run " + n + " failed: " + sum.end_reason);
    data.emplace(n, load_run(n, r.out_dir));
    runs_md << "| " << n << " | " << s.frequency_hz << " | " << s.rate_constant_per_s << " | " << s.ignition_gap_m << " | "
            << s.alpha_min << " | " << sum.source << " | " << fmt(std::round(sum.wall_s * 10) / 10) << " | " << sum.end_reason << " |\n";
  }
  std::ostringstream idx;
  idx << "# millviz figures\n\nmillviz " MILLVIZ_VERSION " (" MILLVIZ_GIT_REVISION "). Paper: Cincotti et al., Figures 2-6. "
         "Each figure has a PNG, an SVG and the CSV of exactly the plotted data.\n\n";
  for (int n : want) {
    std::fprintf(stderr, "figures: figure %d\n", n);
    const auto o = make_figure(n, data, out);
    idx << "## Figure " << n << "\n\n![Figure " << n << "](fig" << n << ".png)\n\n" << o.caption << "\n\nFiles:";
    for (const auto& f : o.files) idx << " [" << f << "](" << f << ")";
    idx << "\n\n";
  }
  idx << "## Runs used\n\n| run | nu [Hz] | k [1/s] | d_ig [m] | alpha_min | trajectory | wall time [s] | end |\n"
         "|---|---|---|---|---|---|---|---|\n" << runs_md.str() << "\nRun outputs (manifests with every parameter): `runs/<run>/`. "
         "Checks against the paper: [validate.md](validate.md).\n";
  write_file_atomic(out / "index.md", idx.str());
  std::ostringstream v;
  v << "# Checks against the paper\n\nWhat the paper says and what millviz measured on the runs of these figures. Where they "
       "differ, see README \"Model\" for the reading of the model; the trajectories are chaotic, so single-run numbers "
       "carry the randomness of one seed.\n\n| claim | paper | millviz | verdict |\n|---|---|---|---|\n";
  for (const auto& c : claims(data)) v << "| " << c.claim << " | " << c.paper << " | " << c.measured << " | " << c.verdict << " |\n";
  write_file_atomic(out / "validate.md", v.str());
  std::printf("wrote %s/ (index.md, validate.md, %zu figures) in %.1f s\n", out.string().c_str(), want.size(), seconds_since(t0));
  return kOk;
}

int list_command() {
  std::printf("%-8s %8s %12s %10s %9s  %s\n", "scene", "nu[Hz]", "k[1/s]", "d_ig[m]", "alpha_min", "description");
  for (const auto& n : embedded_scene_names()) {
    Scene s = load_scene(n);
    std::printf("%-8s %8.3g %12.4g %10.3g %9.3g  %s\n", n.c_str(), s.frequency_hz, s.rate_constant_per_s,
                s.ignition_gap_m, s.alpha_min, s.description.c_str());
  }
  return kOk;
}

int bench_command(const std::string& scene_arg, int threads, const std::string& reading, long steps, int reps,
                  const std::string& mode, const std::string& trajectory_file) {
  Scene s = load_scene(scene_arg);
  if (reading != s.reading) {
    // re-resolve the classes with the other assignment table
    if (s.source.rfind("scenes/", 0) != 0)
      throw SceneError("--reading " + reading + " works with embedded scenes; set [contacts] reading in " + s.source);
    std::string text = "base = \"" + s.name + "\"\n[contacts]\nreading = \"" + reading + "\"\n";
    s = parse_scene({"bench-" + reading + ".toml", text});
  }
  if (mode == "replay") {
    const fs::path f = trajectory_file.empty() ? cache_file(s) : fs::path(trajectory_file);
    if (!fs::exists(f)) throw SceneError("no cached trajectory for " + s.name + " (" + f.string() + "): run `millviz run " + s.name + "` first");
    auto tr = Trajectory::load(f, s, threads);
    const ReactionParams p = ReactionParams::from(s);
    std::vector<double> ms;
    ReplayOutcome o;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = Clock::now();
      o = replay_reaction(*tr, p, s.dt_s, s.seed);
      ms.push_back(seconds_since(t0) * 1e3);
    }
    std::sort(ms.begin(), ms.end());
    const double T = tr->steps() * s.dt_s;
    const double rec = tr->proximity_start_step() >= 0 ? (tr->steps() - tr->proximity_start_step()) * s.dt_s : 0;
    std::printf("replay of %s on %.4g s of cached trajectory (proximity log over the last %.4g s, %zu intervals, "
                "%.3g intervals and %.3g MB per simulated second of log, thresholds", s.name.c_str(), T, rec,
                tr->proximity_intervals(), rec > 0 ? tr->proximity_intervals() / rec : 0.0,
                rec > 0 ? tr->proximity_intervals() * sizeof(ProximityInterval) / rec / 1e6 : 0.0);
    for (double d : tr->needs().thresholds_m) std::printf(" %g", d);
    std::printf(" m): %d ignited\nmedian of %d replays: %.1f ms (min %.1f, max %.1f)\n", o.result.ignited_count(), reps,
                ms[ms.size() / 2], ms.front(), ms.back());
    return kOk;
  }
  SimOptions opt;
  opt.threads = threads;
  Simulation sim(s, opt);
  const long relax = std::lround(2.0 * s.period_s() / s.dt_s);
  std::printf("bench: %d particles + 1 ball, nu = %g Hz, reading = %s, wall scheme = %s, threads = %d, mode = %s\n",
              s.particle_count, s.frequency_hz, s.reading.c_str(), wall_scheme_name(s.wall_scheme), threads, mode.c_str());
  std::printf("relaxing for two swings (%ld steps)...\n", relax);
  std::fflush(stdout);
  while (sim.step_index() < relax) sim.step();
  std::unique_ptr<ProximityRecorder> prox;
  if (mode == "proximity")
    prox = ProximityRecorder::for_scene(shared_thresholds(s), s);
  std::vector<double> rates;
  for (int r = 0; r < reps; ++r) {
    const long b0 = sim.neighbour_builds();
    const auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) {
      sim.step();
      if (prox) prox->after_step(sim);
    }
    const double el = seconds_since(t0);
    const double rate = (s.particle_count + 1.0) * steps / el;
    rates.push_back(rate);
    std::printf("rep %d: %ld steps in %.3f s, %.4g particle-steps/s, %ld neighbour builds, %zu pairs in list", r + 1,
                steps, el, rate, sim.neighbour_builds() - b0, sim.neighbour_pairs());
    if (prox) std::printf(", proximity: %ld candidate builds, %zu candidate pairs, %zu intervals", prox->builds(), prox->candidate_pairs(), prox->interval_count());
    std::printf("\n");
    std::fflush(stdout);
  }
  std::sort(rates.begin(), rates.end());
  std::printf("median of %d reps (min %.4g, max %.4g)\n", reps, rates.front(), rates.back());
  std::printf("particle-steps/s: %.6g\n", rates[rates.size() / 2]);
  return kOk;
}

}  // namespace millviz
