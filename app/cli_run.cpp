// `millviz run` and `millviz render`: one scene through the run pipeline (runs/run.h).
#include <algorithm>
#include <memory>

#include "cli.h"
#include "gl_context.h"
#include "io.h"
#include "run.h"
#include "scene.h"

namespace millviz::cli {

namespace {
std::string& gl_name() {
  static std::string name = "auto";
  return name;
}

// The stills must lie within the scene's horizon, as run's --at must ([reaction] max_time_s, or
// [integration] t_end_s without the reaction); the run stops at the last still [s].
double last_still_s(const RunRequest& r) {
  const Scene sc = load_scene(r.scene_arg);
  const double horizon = sc.reaction_enabled ? sc.max_time_s : sc.t_end_s;
  double last = 0;
  for (double t : r.still_times_s) {
    if (t > horizon + 0.5 * sc.dt_s)
      throw SceneError("--at " + fmt_sig(t, 12) + " is beyond the scene's horizon " + fmt_sig(horizon, 12) + " s (" +
                       (sc.reaction_enabled ? "[reaction] max_time_s" : "[integration] t_end_s") + "); accepted range: 0 <= value <= " +
                       fmt_sig(horizon, 12) + " [s]");
    last = std::max(last, t);
  }
  return last;
}

struct RunFlags {
  RunRequest req;
  std::string out;
  bool no_progress = false;
};

void add_run(CLI::App& app, Commands& out) {
  auto f = std::make_shared<RunFlags>();
  RunRequest& r = f->req;
  auto* c = app.add_subcommand("run", "simulate a scene and write its outputs to out/<scene>/");
  c->add_option("scene", r.scene_arg, "embedded scene name (see `millviz list`) or path to a .toml file")->required();
  c->add_option("--t-end", r.t_end_s, "horizon [s] (default: [reaction] max_time_s, or [integration] t_end_s without the reaction)")
      ->check(CLI::Range(0.0, 1e4));
  c->add_option("--threads", r.threads, "worker threads (results are identical for any count)")->check(CLI::Range(1, 256));
  c->add_option("--out", f->out, "output folder (default out/<scene>)");
  c->add_flag("--no-progress", f->no_progress, "no progress line on stderr");
  add_gl_option(c);
  c->add_flag("--video", r.video, "also write out/<scene>/<scene>.mp4 (H.264, scene keys [render], [video])");
  c->add_option("--at", r.still_times_s, "also write PNG stills at these times [s]")->check(CLI::Range(0.0, 1e4));
  c->add_flag("--no-cache", r.no_cache, "neither read nor write the trajectory cache");
  c->add_option("--inject-nonfinite-at", r.inject_nonfinite_s, "fault injection for tests: a particle's velocity becomes NaN at this time [s]")
      ->check(CLI::Range(0.0, 1e4));
  c->add_option("--checkpoint-every", r.checkpoint_every_s,
                "wall seconds between checkpoints of the trajectory (default 60; 0: every 0.02 s simulated)")
      ->check(CLI::Range(0.0, 1e6));
  out.push_back({c, [f] {
                   f->req.out_dir = f->out;
                   f->req.progress = !f->no_progress;
                   return run_command(f->req);
                 }});
}

void add_render(CLI::App& app, Commands& out) {
  auto f = std::make_shared<RunFlags>();
  RunRequest& r = f->req;
  auto* c = app.add_subcommand("render", "simulate a scene up to the requested times and write PNG stills");
  c->add_option("scene", r.scene_arg, "scene name or path")->required();
  c->add_option("--at", r.still_times_s, "times of the stills [s]")->required()->check(CLI::Range(0.0, 1e4));
  c->add_option("--threads", r.threads, "worker threads")->check(CLI::Range(1, 256));
  c->add_option("--out", f->out, "output folder (default out/<scene>)");
  c->add_flag("--no-cache", r.no_cache, "neither read nor write the trajectory cache");
  add_gl_option(c);
  out.push_back({c, [f] {
                   f->req.out_dir = f->out;
                   f->req.t_end_s = last_still_s(f->req);
                   return run_command(f->req);
                 }});
}
}  // namespace

void add_gl_option(CLI::App* c) {
  c->add_option("--gl", gl_name(), "OpenGL back end for images and video: auto (OSMesa if it loads, else EGL), osmesa, egl")
      ->check(CLI::IsMember({"auto", "osmesa", "egl"}));
}
const std::string& gl_option() { return gl_name(); }

const std::string& scenes_reading() {
  static const std::string r = load_scene("run01").reading;  // the embedded scenes' (scenes/base.toml)
  return r;
}
std::vector<std::string> readings_of(const std::string& reading) {
  return reading == "both" ? std::vector<std::string>{"design", "literal"} : std::vector<std::string>{reading};
}

void add_run_commands(CLI::App& app, Commands& out) {
  add_run(app, out);
  add_render(app, out);
}

}  // namespace millviz::cli
