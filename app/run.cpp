#include "run.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "frames.h"
#include "io.h"
#include "kinematics.h"
#include "observers.h"
#include "reaction.h"
#include "simulation.h"

#ifndef MILLVIZ_GIT_REVISION
#define MILLVIZ_GIT_REVISION "unknown"
#endif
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

int run_command(const RunRequest& req) {
  Scene scene = load_scene(req.scene_arg);
  const bool with_reaction = scene.reaction_enabled;
  // Horizon: --t-end if given; else the reaction's max_time_s (the run stops earlier once alpha_cum
  // reaches 1 - 1e-6), or t_end_s for a mechanics-only scene.
  const double t_end = req.t_end_s >= 0 ? req.t_end_s : (with_reaction ? scene.max_time_s : scene.t_end_s);
  if (!std::isfinite(t_end) || t_end > 1e4)
    throw SceneError("--t-end " + fmt(t_end) + " is out of range; accepted range: 0 <= value <= 10000 [s]");
  require_stable(scene);
  const fs::path out = req.out_dir.empty() ? fs::path("out") / scene.name : req.out_dir;
  ensure_writable_dir(out);
  if (!scene.snapshot_times_s.empty()) ensure_writable_dir(out / "snapshots");

  SimOptions opt;
  opt.threads = req.threads;
  opt.energy_balance = scene.energy_balance;
  opt.track_ball_contacts = scene.impact_log || with_reaction;
  Simulation sim(scene, opt);
  const long total = std::lround(t_end / scene.dt_s);
  std::unique_ptr<ImpactLog> impacts;
  if (scene.impact_log || with_reaction) impacts = std::make_unique<ImpactLog>(scene.impact_gap_m);
  std::unique_ptr<OnlineReaction> reaction;
  if (with_reaction)
    reaction = std::make_unique<OnlineReaction>(ReactionParams::from(scene), scene.particle_count,
                                                scene.particle_radius_m(), scene.seed);
  const double target = 1.0 - 1e-6;  // alpha_cum at which a reaction run is complete
  const auto snap_steps = steps_for_times(scene.snapshot_times_s, scene.dt_s);
  // Frames: every frame interval for the video, and the requested stills.
  const long frame_every = std::max(1L, std::lround(scene.frame_interval_s / scene.dt_s));
  const auto still_steps = steps_for_times(req.still_times_s, scene.dt_s);
  for (double t : req.still_times_s)
    if (t > t_end + 0.5 * scene.dt_s)
      throw SceneError("--at " + fmt(t) + " is beyond the run's horizon " + fmt(t_end) + " s; accepted range: 0 <= value <= " + fmt(t_end) + " [s]");
  std::size_t next_still = 0;
  std::vector<FrameRecord> video_frames, still_frames;
  const auto hist_steps = steps_for_times(scene.histogram_times_s, scene.dt_s);
  std::size_t next_snap = 0, next_hist = 0;
  std::vector<Histogram> hists;
  std::vector<std::string> written;
  std::ostringstream energy_csv;
  const long energy_every = std::max(1L, std::lround(1e-4 / scene.dt_s));  // one row per 0.1 ms
  if (opt.energy_balance) energy_csv << "t_s,kinetic_J,spring_J,work_fictitious_J,dissipated_J,residual_J\n";

  auto observe = [&]() {
    const long st = sim.step_index();
    if (impacts) impacts->after_step(sim);
    if (reaction) reaction->after_step(sim, impacts.get());
    while (next_snap < snap_steps.size() && snap_steps[next_snap] == st) {
      char name[64];
      std::snprintf(name, sizeof name, "snap_%09ld.vtk", st);
      std::vector<double> alpha;
      if (reaction) alpha = reaction->alphas(sim.time_s());
      write_file_atomic(out / "snapshots" / name, vtk_snapshot(sim, reaction ? &alpha : nullptr));
      written.push_back(std::string("snapshots/") + name);
      ++next_snap;
    }
    if (req.video && st % frame_every == 0) video_frames.push_back(capture_frame(sim));
    while (next_still < still_steps.size() && still_steps[next_still] == st) {
      still_frames.push_back(capture_frame(sim));
      ++next_still;
    }
    while (next_hist < hist_steps.size() && hist_steps[next_hist] == st) {
      hists.push_back(x_histogram(sim, scene.histogram_bin_m));
      ++next_hist;
    }
    if (opt.energy_balance && st % energy_every == 0) {
      const auto& e = sim.energy();
      energy_csv << fmt(sim.time_s()) << ',' << fmt(e.kinetic_j) << ',' << fmt(e.spring_j) << ','
                 << fmt(e.work_fictitious_j) << ',' << fmt(e.dissipated_j) << ',' << fmt(e.residual_j()) << '\n';
    }
  };
  // skip requests before the start, and observe the initial state
  while (next_snap < snap_steps.size() && snap_steps[next_snap] < 0) ++next_snap;
  while (next_hist < hist_steps.size() && hist_steps[next_hist] < 0) ++next_hist;
  observe();

  Progress progress(req.progress, total, scene.dt_s);
  const auto t0 = Clock::now();
  std::string end_reason = "t_end reached";
  int status = kOk;
  std::string failure;
  double dem_stop_s = -1;  // when the mechanics stopped because the reaction no longer needed it
  double video_until_s = -1;  // with --video: frames go on until every ignited particle has alpha >= 0.99
  try {
    while (sim.step_index() < total) {
      sim.step();
      observe();
      progress.update(sim.step_index());
      if (reaction && reaction->ignited()) {
        const bool outputs_pending =
            next_snap < snap_steps.size() || next_hist < hist_steps.size() || next_still < still_steps.size();
        if (outputs_pending) continue;
        if (video_until_s >= 0) {
          if (sim.time_s() >= video_until_s) break;
          continue;
        }
        // Every particle reacts: alpha_cum(t) is now closed-form, the mechanics is not needed.
        // Or nobody is left in its window: no further ignition can happen.
        if (reaction->ignited_count() == sim.particle_count() || sim.time_s() > reaction->last_window_close_s()) {
          dem_stop_s = sim.time_s();
          if (!req.video) break;
          double last = 0;
          for (double t : reaction->ignition_times())
            if (std::isfinite(t)) last = std::max(last, t);
          video_until_s = last + jmak_time(scene.rate_constant_per_s, scene.avrami_exponent, 0.99);
        }
      }
    }
  } catch (const NonFiniteError& e) {
    end_reason = "non-finite state";
    failure = e.what();
    status = kNonFinite;
  }
  progress.done();
  const double wall = seconds_since(t0);

  if (impacts && scene.impact_log) {
    write_file_atomic(out / "impacts.csv", impacts->csv());
    written.push_back("impacts.csv");
  }
  nlohmann::ordered_json rj;
  int reaction_status = kOk;
  if (reaction && status == kOk) {
    // alpha_cum on a uniform grid up to completion (closed form past the end of the mechanics) or the horizon
    const double dtg = scene.alpha_cum_interval_s;
    const bool all = reaction->ignited_count() == sim.particle_count();
    const double t_stop = all ? t_end : sim.time_s();
    std::ostringstream a;
    a << "t_s,alpha_cum,n_ignited\n";
    const auto& tig = reaction->ignition_times();
    std::vector<double> sorted_tig(tig.begin(), tig.end());
    std::sort(sorted_tig.begin(), sorted_tig.end());
    double t_done = -1, t01 = -1, t05 = -1, t09 = -1, last = 0;
    for (long k = 0;; ++k) {
      const double t = k * dtg;
      if (t > t_stop + 1e-12) break;
      const double ac = reaction->alpha_cum(t);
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
    write_file_atomic(out / "ignition.csv", reaction->ignition_csv());
    written.push_back("alpha_cum.csv");
    written.push_back("ignition.csv");
    const auto& ig = reaction->first_ignition();
    if (!reaction->ignited()) {
      end_reason = "no ball-base impact compressed a particle after relaxation (t >= " +
                   fmt(scene.relaxation_periods * scene.period_s()) + " s): the reaction never ignited";
      reaction_status = kNoIgnition;
    } else if (t_done >= 0) {
      end_reason = "alpha_cum reached 1 - 1e-6";
    } else if (all) {
      end_reason = "horizon reached before alpha_cum reached 1 - 1e-6 (every particle ignited)";
    } else if (dem_stop_s >= 0) {
      end_reason = "reaction extinguished: no reacting particle inside its window, " +
                   std::to_string(sim.particle_count() - reaction->ignited_count()) + " particles never ignited";
    } else {
      end_reason = "horizon reached before alpha_cum reached 1 - 1e-6";
    }
    rj["ignition"] = {{"particle", ig.particle}, {"t_s", ig.t_s}, {"wall", ig.wall >= 0 ? wall_name(ig.wall) : "none"},
                      {"impact_speed_m_s", ig.impact_speed_m_s}, {"candidates", ig.candidates}};
    rj["ignited"] = reaction->ignited_count();
    rj["alpha_cum_final"] = last;
    rj["t_alpha_cum_0.1_s"] = t01 >= 0 ? nlohmann::ordered_json(t01) : nlohmann::ordered_json(nullptr);
    rj["t_alpha_cum_0.5_s"] = t05 >= 0 ? nlohmann::ordered_json(t05) : nlohmann::ordered_json(nullptr);
    rj["t_alpha_cum_0.9_s"] = t09 >= 0 ? nlohmann::ordered_json(t09) : nlohmann::ordered_json(nullptr);
    rj["t_complete_s"] = t_done >= 0 ? nlohmann::ordered_json(t_done) : nlohmann::ordered_json(nullptr);
    rj["mechanics_stopped_at_s"] = dem_stop_s >= 0 ? nlohmann::ordered_json(dem_stop_s) : nlohmann::ordered_json(nullptr);
  }
  if (!scene.histogram_times_s.empty()) {
    write_file_atomic(out / "x_histograms.csv", histograms_csv(hists, sim.particle_count()));
    written.push_back("x_histograms.csv");
  }
  if (opt.energy_balance) {
    write_file_atomic(out / "energy.csv", energy_csv.str());
    written.push_back("energy.csv");
  }

  nlohmann::ordered_json vj;
  if (status == kOk && (req.video || !still_frames.empty())) {
    std::vector<double> tig;
    if (reaction) tig = reaction->ignition_times();
    if (!still_frames.empty()) {
      DrawTimes dt;
      for (auto& n : write_stills(scene, still_frames, tig, out, &dt)) written.push_back(n);
      vj["stills"] = {{"frames", dt.frames}, {"render_ms_per_frame", dt.render_ms_per_frame},
                      {"png_ms_per_frame", dt.png_ms_per_frame}};
    }
    if (req.video) {
      const std::string name = scene.name + ".mp4";
      const auto t0v = Clock::now();
      DrawTimes dt = write_video(scene, video_frames, tig, out / name, req.progress);
      written.push_back(name);
      vj["video"] = {{"file", name}, {"frames", dt.frames}, {"frame_interval_s", frame_every * scene.dt_s},
                     {"frame_rate_hz", scene.frame_rate_hz}, {"duration_s", double(dt.frames) / scene.frame_rate_hz},
                     {"frames_source", "recorded by this run"}, {"render_ms_per_frame", dt.render_ms_per_frame},
                     {"encode_ms_per_frame", dt.encode_ms_per_frame}, {"wall_time_s", seconds_since(t0v)}};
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
  m["steps"] = sim.step_index();
  m["simulated_time_s"] = sim.time_s();
  m["wall_time_s"] = wall;
  m["particle_steps_per_s"] = wall > 0 ? (sim.particle_count() + 1.0) * sim.step_index() / wall : 0.0;
  m["threads"] = req.threads;
  m["end_reason"] = end_reason;
  if (!failure.empty()) m["failure"] = failure;
  nlohmann::ordered_json ei;
  if (opt.energy_balance) {
    const auto& e = sim.energy();
    ei["energy_balance_residual_J"] = e.max_abs_residual_j;
    ei["energy_dissipated_J"] = e.dissipated_j;
    ei["energy_balance_residual_rel"] = e.dissipated_j > 0 ? e.max_abs_residual_j / e.dissipated_j : 0.0;
  } else {
    ei["energy_balance_residual_J"] = nullptr;
  }
  nlohmann::ordered_json mo, w0;
  for (int c = 0; c < kPairClassCount; ++c) mo[pair_class_name(static_cast<PairClass>(c))] = sim.max_overlap_ratio()[c];
  ei["max_overlap_ratio"] = mo;
  for (const auto& r : stability_report(scene, false)) {
    w0[pair_class_name(r.cls)] = {{"omega0_dt", r.analysis.omega0_dt}, {"scheme", r.scheme}};
  }
  ei["contact_classes"] = w0;
  m["error_indicators"] = ei;
  if (reaction) m["reaction"] = rj;
  if (!vj.empty()) m["images"] = vj;
  m["neighbour_builds"] = sim.neighbour_builds();
  if (impacts) m["impacts"] = impacts->impacts().size();
  m["notes"] = sim.notes();
  written.push_back("manifest.json");
  m["outputs"] = written;
  write_file_atomic(out / "manifest.json", m.dump(2) + "\n");
  if (status != kOk) std::cerr << "millviz: " << failure << "\n  outputs written so far are in " << out.string() << "\n";
  if (reaction_status != kOk) {
    std::cerr << "millviz: " << end_reason << "\n";
    status = reaction_status;
  } else if (reaction && status == kOk) {
    std::cout << end_reason << "\n";
  }
  std::cout << "wrote " << out.string() << "/ (" << written.size() << " files): " << sim.step_index() << " steps, "
            << fmt(sim.time_s()) << " s simulated in " << fmt(std::round(wall * 100) / 100) << " s\n";
  return status;
}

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
  const double pi = 3.14159265358979323846;
  const double vp = pi / 6 * std::pow(s.particle_diameter_m, 3), vb = pi / 6 * std::pow(s.ball_diameter_m, 3);
  std::printf("\nimplied densities: powder %.4g kg/m^3, ball %.4g kg/m^3 (mass and diameter are independent inputs)\n",
              s.particle_mass_kg / vp, s.ball_mass_kg / vb);
  const auto mp = vial_motion_params(s);
  const double w = 2 * pi * s.frequency_hz;
  std::printf("vial: peak centre acceleration %.4g m/s^2 = %.3g g (sampled; L theta0 w^2 = %.4g m/s^2), "
              "stroke 2 L sin(theta0) = %.4g m, peak speed L theta0 w = %.4g m/s\n",
              peak_centre_acceleration(mp), peak_centre_acceleration(mp) / 9.80665,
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

int list_command() {
  std::printf("%-8s %8s %12s %10s %9s  %s\n", "scene", "nu[Hz]", "k[1/s]", "d_ig[m]", "alpha_min", "description");
  for (const auto& n : embedded_scene_names()) {
    Scene s = load_scene(n);
    std::printf("%-8s %8.3g %12.4g %10.3g %9.3g  %s\n", n.c_str(), s.frequency_hz, s.rate_constant_per_s,
                s.ignition_gap_m, s.alpha_min, s.description.c_str());
  }
  return kOk;
}

int bench_command(const std::string& scene_arg, int threads, const std::string& reading, long steps, int reps) {
  Scene s = load_scene(scene_arg);
  if (reading != s.reading) {
    // re-resolve the classes with the other assignment table
    if (s.source.rfind("scenes/", 0) != 0)
      throw SceneError("--reading " + reading + " works with embedded scenes; set [contacts] reading in " + s.source);
    std::string text = "base = \"" + s.name + "\"\n[contacts]\nreading = \"" + reading + "\"\n";
    s = parse_scene({"bench-" + reading + ".toml", text});
  }
  SimOptions opt;
  opt.threads = threads;
  Simulation sim(s, opt);
  const long relax = std::lround(2.0 * s.period_s() / s.dt_s);
  std::printf("bench: %d particles + 1 ball, nu = %g Hz, reading = %s, wall scheme = %s, threads = %d\n",
              s.particle_count, s.frequency_hz, s.reading.c_str(), wall_scheme_name(s.wall_scheme), threads);
  std::printf("relaxing for two swings (%ld steps)...\n", relax);
  std::fflush(stdout);
  while (sim.step_index() < relax) sim.step();
  std::vector<double> rates;
  for (int r = 0; r < reps; ++r) {
    const long b0 = sim.neighbour_builds();
    const auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) sim.step();
    const double el = seconds_since(t0);
    const double rate = (s.particle_count + 1.0) * steps / el;
    rates.push_back(rate);
    std::printf("rep %d: %ld steps in %.3f s, %.4g particle-steps/s, %ld neighbour builds, %zu pairs in list\n", r + 1,
                steps, el, rate, sim.neighbour_builds() - b0, sim.neighbour_pairs());
    std::fflush(stdout);
  }
  std::sort(rates.begin(), rates.end());
  std::printf("median of %d reps (min %.4g, max %.4g)\n", reps, rates.front(), rates.back());
  std::printf("particle-steps/s: %.6g\n", rates[rates.size() / 2]);
  return kOk;
}

}  // namespace millviz
