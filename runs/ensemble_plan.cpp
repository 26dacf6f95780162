// The plan of an ensemble (docs/clusters.md "On a cluster"): DIR/plan.json lists one task per trajectory (its
// members, seed, reading, horizon, proximity thresholds); `millviz task DIR <i>` runs task i through
// run_scene and marks it done with DIR/tasks/<i>/done.json, written last; `millviz collect DIR` merges
// the finished tasks into the ensemble's outputs. The local `millviz ensemble` is the same three steps.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "batch.h"
#include "ensemble.h"
#include "git_revision.h"
#include "hash.h"
#include "io.h"
#include "pipeline.h"
#include "run_folder.h"
#include "serial.h"
#include "simulation.h"

namespace millviz {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

constexpr const char* kPlanFormat = "millviz ensemble plan";
constexpr int kPlanVersion = 1;


// The variant scene of a member: the run with [integration] seed and [contacts] reading set, written
// beside the outputs so that every member says exactly what it ran. A member writes the scene's
// snapshot_times_s (the claims read them) but not the series evenly spaced over the run
// ([output] snapshot_count = 0): nine more snapshots of 0.9 MB per run would more than double an ensemble.
std::string variant_text(const std::string& base_ref, const std::string& reading, int seed) {
  return "base = \"" + base_ref + "\"\n[integration]\nseed = " + std::to_string(seed) + "\n[contacts]\nreading = \"" + reading +
         "\"\n[output]\nsnapshot_count = 0\n";
}
fs::path variant_file(const std::string& run, const std::string& reading, int seed) {
  return fs::path("scenes") / reading / (run + "-seed" + std::to_string(seed) + ".toml");
}

json task_json(const PlanTask& t) {
  json j;
  j["index"] = t.index;
  j["reading"] = t.reading;
  j["seed"] = t.seed;
  j["frequency_hz"] = t.nu_hz;
  j["mechanical_input_hash"] = t.mechanical_input_hash;
  j["horizon_s"] = t.horizon_s;
  j["proximity_thresholds_m"] = t.thresholds_m;
  json ms = json::array();
  for (const auto& m : t.members) {
    json mj;
    mj["run"] = m.run;
    mj["scene_file"] = m.scene_file.generic_string();
    mj["scene"] = m.scene_text;
    mj["out"] = m.out.generic_string();
    mj["input_hash"] = m.input_hash;
    mj["rate_constant_per_s"] = m.scene.rate_constant_per_s;
    mj["ignition_gap_m"] = m.scene.ignition_gap_m;
    mj["alpha_min"] = m.scene.alpha_min;
    mj["horizon_s"] = m.horizon_s;
    ms.push_back(mj);
  }
  j["runs"] = ms;
  return j;
}

std::string digest_of(const json& task) { return sha256_hex(task.dump()); }

fs::path task_dir(const EnsemblePlan& p, int i) { return p.dir / "tasks" / std::to_string(i); }
fs::path log_file(const EnsemblePlan& p, int i) { return p.dir / "logs" / ("task-" + std::to_string(i) + ".log"); }

json plan_json(const EnsemblePlan& p) {
  json j;
  j["format"] = kPlanFormat;
  j["format_version"] = kPlanVersion;
  j["millviz_version"] = MILLVIZ_VERSION;
  j["git_revision"] = MILLVIZ_GIT_REVISION;
  j["scenes"] = p.scenes;
  j["seeds"] = p.seeds;
  j["readings"] = p.readings;
  j["cache"] = p.cache_text;
  j["threads"] = p.threads;
  j["keep_logs"] = p.keep_logs;
  j["checkpoint_every_s"] = p.checkpoint_every_s;
  if (p.slurm) {
    json s;
    s["partition"] = p.slurm->partition;
    s["time"] = p.slurm->time;
    s["cpus_per_task"] = p.slurm->cpus_per_task;
    s["max_running"] = p.slurm->max_running;
    j["slurm"] = s;
  }
  j["tasks"] = json::array();
  for (const auto& t : p.tasks) j["tasks"].push_back(task_json(t));
  return j;
}

// A member is finished when its manifest has an end reason (run_scene writes the manifest last).
bool finished(const fs::path& out) {
  const fs::path f = out / run_files::kManifest;
  if (!fs::exists(f)) return false;
  try {
    return nlohmann::json::parse(read_file(f)).contains("end_reason");
  } catch (const std::exception&) {
    return false;
  }
}

// The exit status main() gives an exception (docs/commands.md).
int exit_status_of(const std::exception& e) {
  if (dynamic_cast<const SceneError*>(&e) || dynamic_cast<const CorruptFileError*>(&e)) return kBadInput;
  if (dynamic_cast<const WriteError*>(&e)) return kRuntimeFailure;
  if (dynamic_cast<const OutputError*>(&e)) return kBadInput;
  if (dynamic_cast<const UnstableSchemeError*>(&e)) return kRefused;
  return kRuntimeFailure;
}

std::string host_name() {
  char b[256] = {};
  return gethostname(b, sizeof b - 1) == 0 ? std::string(b) : std::string("unknown");
}

// The result of a task if it is there and belongs to this plan's entry.
std::optional<nlohmann::json> read_marker(const fs::path& f, const PlanTask& t) {
  if (!fs::exists(f)) return std::nullopt;
  try {
    auto j = nlohmann::json::parse(read_file(f));
    if (j.value("task", -1) == t.index && j.value("digest", std::string()) == t.digest && j.contains("status") &&
        j["status"].is_number_integer())
      return j;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::string task_label(const PlanTask& t) {
  std::string runs;
  for (const auto& m : t.members) runs += (runs.empty() ? "" : ", ") + m.run;
  char b[96];
  std::snprintf(b, sizeof b, "%s, seed %d, %g Hz", t.reading.c_str(), t.seed, t.nu_hz);
  return std::string(b) + ": " + runs;
}

// The last `n` non-empty lines of a log, joined by " | ".
std::string log_tail(const fs::path& f, std::size_t n) {
  std::istringstream in(read_file(f));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    while (!l.empty() && (l.back() == '\r' || l.back() == ' ')) l.pop_back();
    const auto cr = l.rfind('\r');  // a progress line: its last state
    if (cr != std::string::npos) l = l.substr(cr + 1);
    if (!l.empty()) lines.push_back(l);
  }
  std::string s;
  for (std::size_t k = lines.size() > n ? lines.size() - n : 0; k < lines.size(); ++k) s += (s.empty() ? "" : " | ") + lines[k];
  return s;
}

// ---- reading plan.json, every field checked ----

struct Field {
  const fs::path& file;
  std::string where;
  [[noreturn]] void fail(const std::string& what) const {
    throw SceneError(file.string() + ": " + (where.empty() ? "" : "field " + where + ": ") + what +
                     "; make the plan again with millviz ensemble ... --plan DIR (or --slurm DIR)");
  }
  Field at(const std::string& key) const { return {file, where.empty() ? key : where + "." + key}; }
  Field at(std::size_t i) const { return {file, where + "[" + std::to_string(i) + "]"}; }
};
const json& need(const json& j, const Field& f, const char* key) {
  if (!j.is_object() || !j.contains(key)) f.at(key).fail("missing");
  return j[key];
}
std::string text(const json& j, const Field& f, const char* key) {
  const auto& v = need(j, f, key);
  if (!v.is_string()) f.at(key).fail("must be text");
  return v.get<std::string>();
}
double number(const json& j, const Field& f, const char* key, double lo, double hi) {
  const auto& v = need(j, f, key);
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi)
    f.at(key).fail(v.dump() + " is out of range; accepted range: " + fmt(lo) + " <= value <= " + fmt(hi));
  return v.get<double>();
}
int integer(const json& j, const Field& f, const char* key, long lo, long hi) {
  const auto& v = need(j, f, key);
  if (!v.is_number_integer() || v.get<long>() < lo || v.get<long>() > hi)
    f.at(key).fail(v.dump() + " is out of range; accepted range: integer " + std::to_string(lo) + " <= value <= " + std::to_string(hi));
  return static_cast<int>(v.get<long>());
}
bool boolean(const json& j, const Field& f, const char* key) {
  const auto& v = need(j, f, key);
  if (!v.is_boolean()) f.at(key).fail("must be true or false");
  return v.get<bool>();
}
// A path inside DIR: relative, without "..".
fs::path inner_path(const json& j, const Field& f, const char* key) {
  const fs::path p = text(j, f, key);
  bool up = false;
  for (const auto& part : p) up = up || part == "..";
  if (p.empty() || p.is_absolute() || up) f.at(key).fail("\"" + p.string() + "\" must be a path inside the plan's folder");
  return p;
}

void check_request(const EnsembleRequest& req) {
  if (req.seeds < 1 || req.seeds > 10000) throw SceneError("--seeds " + std::to_string(req.seeds) + " is out of range; accepted range: 1 <= value <= 10000");
  if (req.jobs < 1 || req.jobs > 256) throw SceneError("--jobs " + std::to_string(req.jobs) + " is out of range; accepted range: 1 <= value <= 256");
  if (req.threads < 1 || req.threads > 256) throw SceneError("--threads " + std::to_string(req.threads) + " is out of range; accepted range: 1 <= value <= 256");
  if (!(req.checkpoint_every_s >= 0 && req.checkpoint_every_s <= 1e6))
    throw SceneError("--checkpoint-every " + fmt(req.checkpoint_every_s) + " is out of range; accepted range: 0 <= value <= 1000000 [s]");
  if (req.slurm) check_slurm_options(*req.slurm);
}

// The members of the ensemble in the order reading, seed, run, each with its variant scene parsed.
std::vector<PlanMember> plan_members(const EnsembleRequest& req, const fs::path& dir) {
  const std::vector<std::string> runs = expand_scene_args(req.scenes);
  std::map<std::string, std::pair<Scene, std::string>> bases;  // run argument -> scene, its reference in a variant
  for (const auto& run : runs) {
    Scene base = load_scene(run);
    const std::string ref = base_reference(base, run);
    bases.emplace(run, std::make_pair(std::move(base), ref));
  }
  std::vector<PlanMember> members;
  for (const auto& reading : req.readings)
    for (int seed = 1; seed <= req.seeds; ++seed)
      for (const auto& run : runs) {
        const auto& [base, ref] = bases.at(run);
        PlanMember m;
        m.run = base.name, m.reading = reading, m.seed = seed;
        m.scene_file = variant_file(base.name, reading, seed);
        m.out = fs::path("runs") / reading / ("seed" + std::to_string(seed)) / base.name;
        m.scene_text = req.keys.text.empty() ? variant_text(ref, reading, seed)
                                             : overlay_scene_text(ref, req.keys, {{"integration", "seed", std::to_string(seed)},
                                                                                  {"contacts", "reading", "\"" + reading + "\""}});
        m.scene = parse_scene({(dir / m.scene_file).string(), m.scene_text});
        m.input_hash = full_input_hash(m.scene);
        m.horizon_s = horizon_of(m.scene);
        members.push_back(std::move(m));
      }
  return members;
}

SlurmOptions read_slurm(const json& js, const Field& f) {
  SlurmOptions o;
  o.partition = text(js, f, "partition");
  o.time = text(js, f, "time");
  o.cpus_per_task = integer(js, f, "cpus_per_task", 1, 256);
  o.max_running = integer(js, f, "max_running", 0, 100000);
  try {
    check_slurm_options(o);
  } catch (const SceneError& e) {
    f.fail(e.what());
  }
  return o;
}

// One entry of plan.json's "tasks" (the i-th); `outs`: the run folders of the tasks before it.
PlanTask read_task(const json& tj, const Field& f, std::size_t i, const fs::path& dir, std::set<std::string>& outs) {
  PlanTask t;
  t.index = integer(tj, f, "index", static_cast<long>(i), static_cast<long>(i));
  t.reading = text(tj, f, "reading");
  if (t.reading != "design" && t.reading != "literal") f.at("reading").fail("\"" + t.reading + "\" must be design or literal");
  t.seed = integer(tj, f, "seed", 1, 10000);
  t.nu_hz = number(tj, f, "frequency_hz", 0, 100);
  t.mechanical_input_hash = text(tj, f, "mechanical_input_hash");
  t.horizon_s = number(tj, f, "horizon_s", 0, 1e4);
  const auto& th = need(tj, f, "proximity_thresholds_m");
  if (!th.is_array()) f.at("proximity_thresholds_m").fail("must be a list of numbers [m]");
  for (std::size_t k = 0; k < th.size(); ++k) {
    const Field fk = f.at("proximity_thresholds_m").at(k);
    if (!th[k].is_number() || !(th[k].get<double>() > 0 && th[k].get<double>() < 1)) fk.fail(th[k].dump() + " must be a gap in (0, 1) [m]");
    t.thresholds_m.push_back(th[k].get<double>());
  }
  const auto& runs = need(tj, f, "runs");
  if (!runs.is_array() || runs.empty()) f.at("runs").fail("must be a non-empty list");
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Field fm = f.at("runs").at(k);
    PlanMember m;
    m.run = text(runs[k], fm, "run");
    m.reading = t.reading, m.seed = t.seed;
    m.scene_file = inner_path(runs[k], fm, "scene_file");
    m.scene_text = text(runs[k], fm, "scene");
    m.out = inner_path(runs[k], fm, "out");
    if (!outs.insert(m.out.lexically_normal().string()).second) fm.at("out").fail("\"" + m.out.string() + "\" is the run folder of another run too");
    m.input_hash = text(runs[k], fm, "input_hash");
    m.horizon_s = number(runs[k], fm, "horizon_s", 0, 1e4);
    m.scene_file = dir / m.scene_file;
    m.out = dir / m.out;
    t.members.push_back(std::move(m));
  }
  return t;
}

// plan.json's settings of the whole plan (threads, checkpoints, seeds, scenes, readings).
void read_settings(const json& j, const Field& top, EnsemblePlan& p) {
  p.threads = integer(j, top, "threads", 1, 256);
  p.keep_logs = boolean(j, top, "keep_logs");
  p.checkpoint_every_s = number(j, top, "checkpoint_every_s", 0, 1e6);
  p.seeds = integer(j, top, "seeds", 1, 10000);
  for (const char* key : {"scenes", "readings"}) {
    const auto& a = need(j, top, key);
    if (!a.is_array()) top.at(key).fail("must be a list of text");
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) top.at(key).at(i).fail("must be text");
      (std::string(key) == "scenes" ? p.scenes : p.readings).push_back(a[i].get<std::string>());
    }
  }
}

}  // namespace

std::vector<std::string> expand_scene_args(const std::vector<std::string>& scenes) {
  std::vector<std::string> out;
  for (const auto& s : scenes) {
    if (s == "table1") {
      for (const auto& n : embedded_scene_names())
        if (n.rfind("run", 0) == 0) out.push_back(n);
    } else {
      out.push_back(s);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string base_reference(const Scene& base, const std::string& run_arg) {
  return base.source.rfind("scenes/", 0) == 0 ? base.name : fs::absolute(run_arg).string();
}

EnsemblePlan make_plan(const EnsembleRequest& req) {
  check_request(req);
  EnsemblePlan p;
  p.dir = req.out.empty() ? fs::path("out") / "ensemble" : req.out;
  if (!req.cache.empty()) p.cache_text = fs::absolute(req.cache).lexically_normal().string();
  else if (req.plan_only) p.cache_text = "cache";  // beside the plan: on the cluster's shared folder
  else p.cache_text = fs::absolute(TrajectoryStore::default_dir()).string();
  p.cache = fs::path(p.cache_text).is_absolute() ? fs::path(p.cache_text) : p.dir / p.cache_text;
  p.threads = req.slurm ? req.slurm->cpus_per_task : req.threads;
  p.keep_logs = req.keep_logs;
  p.checkpoint_every_s = req.checkpoint_every_s;
  p.seeds = req.seeds;
  p.scenes = req.scenes;
  p.readings = req.readings;
  p.slurm = req.slurm;

  // the members in the order reading, seed, run; one task per trajectory (batch.h), the tasks ordered by
  // reading, seed, frequency and mechanical input hash
  std::vector<PlanMember> members = plan_members(req, p.dir);
  std::vector<Scene> scenes;
  for (const auto& m : members) scenes.push_back(m.scene);
  for (const TrajectoryGroup& g : group_by_trajectory(scenes)) {
    PlanTask t;
    const PlanMember& first = members[g.runs.front()];
    t.reading = first.reading, t.seed = first.seed, t.nu_hz = first.scene.frequency_hz, t.mechanical_input_hash = g.mechanical_input_hash;
    t.thresholds_m = g.thresholds_m, t.horizon_s = g.horizon_s;
    for (std::size_t k : g.runs) t.members.push_back(members[k]);
    p.tasks.push_back(std::move(t));
  }
  std::stable_sort(p.tasks.begin(), p.tasks.end(), [](const PlanTask& a, const PlanTask& b) {
    return std::tie(a.reading, a.seed, a.nu_hz, a.mechanical_input_hash) < std::tie(b.reading, b.seed, b.nu_hz, b.mechanical_input_hash);
  });
  for (auto& t : p.tasks) {
    t.index = static_cast<int>(&t - p.tasks.data());
    t.digest = digest_of(task_json(t));
  }
  return p;
}

void write_plan(const EnsemblePlan& p) {
  ensure_writable_dir(p.dir);
  auto write_if_changed = [](const fs::path& f, const std::string& s) {
    if (!fs::exists(f) || read_file(f) != s) write_file_atomic(f, s);
  };
  for (const auto& t : p.tasks)
    for (const auto& m : t.members) {
      const fs::path f = p.dir / m.scene_file;
      ensure_writable_dir(f.parent_path());
      write_if_changed(f, m.scene_text);
    }
  if (p.slurm) ensure_writable_dir(p.dir / "logs");  // Slurm opens the logs there; it does not create folders
  write_if_changed(p.dir / "plan.json", plan_json(p).dump(2) + "\n");
}

EnsemblePlan load_plan(const fs::path& dir, bool with_scenes) {
  const fs::path file = dir / "plan.json";
  if (!fs::is_directory(dir)) throw SceneError(dir.string() + ": no such folder (a plan's folder holds plan.json; make one with millviz ensemble ... --plan DIR)");
  if (!fs::exists(file)) throw SceneError(file.string() + ": no such file; make the plan with millviz ensemble ... --plan DIR (or --slurm DIR)");
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const json::parse_error& e) {
    throw SceneError(file.string() + ": not valid JSON (" + e.what() + "); make the plan again with millviz ensemble ... --plan DIR");
  }
  const Field top{file, ""};
  if (!j.is_object() || !j.contains("format") || j["format"] != kPlanFormat)
    top.fail("not a millviz ensemble plan (its \"format\" is not \"" + std::string(kPlanFormat) + "\")");
  integer(j, top, "format_version", kPlanVersion, kPlanVersion);
  EnsemblePlan p;
  p.dir = dir;
  p.cache_text = text(j, top, "cache");
  if (p.cache_text.empty()) top.at("cache").fail("must name a folder");
  p.cache = fs::path(p.cache_text).is_absolute() ? fs::path(p.cache_text) : dir / p.cache_text;
  read_settings(j, top, p);
  if (j.contains("slurm")) p.slurm = read_slurm(j["slurm"], top.at("slurm"));
  const auto& tasks = need(j, top, "tasks");
  if (!tasks.is_array() || tasks.empty()) top.at("tasks").fail("must be a non-empty list");
  std::set<std::string> outs;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const Field f = top.at("tasks").at(i);
    const json& tj = tasks[i];
    PlanTask t = read_task(tj, f, i, dir, outs);
    t.digest = digest_of(tj);
    p.tasks.push_back(std::move(t));
  }
  if (with_scenes)
    for (auto& t : p.tasks) load_task_scenes(p, t);
  return p;
}

void load_task_scenes(const EnsemblePlan& p, PlanTask& t) {
  for (auto& m : t.members) {
    if (!fs::exists(m.scene_file)) throw SceneError(m.scene_file.string() + ": no such scene file (task " + std::to_string(t.index) + " of " + (p.dir / "plan.json").string() + " runs it)");
    if (read_file(m.scene_file) != m.scene_text)
      throw SceneError(m.scene_file.string() + ": differs from the scene of task " + std::to_string(t.index) + " in " + (p.dir / "plan.json").string() + "; make the plan again");
    m.scene = load_scene(m.scene_file.string());
    if (full_input_hash(m.scene) != m.input_hash)
      throw SceneError(m.scene_file.string() + ": its inputs (or its base scene's) changed since the plan was made (input hash " +
                       full_input_hash(m.scene).substr(0, 16) + ", plan.json says " + m.input_hash.substr(0, 16) + "); make the plan again");
  }
}

namespace {
// The members of task `index` not finished yet, through run_scene on one store of the plan's cache (the
// trajectory resumed from its checkpoint); returns the worst status of the runs.
int run_members(const EnsemblePlan& plan, int index, int threads, bool verbose, bool log_thread, TrajectoryStore& store) {
  const PlanTask& t = plan.tasks.at(static_cast<std::size_t>(index));
  int worst = kOk;
  for (std::size_t k = 0; k < t.members.size(); ++k) {
    const PlanMember& m = t.members[k];
    if (finished(m.out)) continue;
    RunRequest r;
    r.scene_arg = m.scene_file.string();
    r.threads = threads;
    r.out_dir = m.out;
    r.verbose = false;
    r.progress = false;
    r.keep_trajectory = true;
    r.log_thread = log_thread;
    r.engine_on_log_core = log_thread;  // that core is idle until the log starts (the same bits)
    r.store = &store;
    r.thresholds_m = t.thresholds_m;
    r.checkpoint_every_s = plan.checkpoint_every_s;
    const RunSummary s = run_scene(r);
    if (s.status != kOk && s.status != kNoIgnition) worst = s.status;
    if (verbose)
      std::fprintf(stderr, "task %d: %s (%zu of %zu) written in %.1f s: %s; trajectory: %s\n", index, m.run.c_str(), k + 1,
                   t.members.size(), s.wall_s, s.end_reason.c_str(), s.source.c_str());
  }
  return worst;
}

// DIR/tasks/<index>/done.json: the task's digest, status, runs, host, threads, wall time and build.
std::string done_json(const EnsemblePlan& plan, int index, int worst, int threads, double wall_s) {
  const PlanTask& t = plan.tasks.at(static_cast<std::size_t>(index));
  nlohmann::ordered_json d;
  d["task"] = index;
  d["digest"] = t.digest;
  d["status"] = worst;
  d["runs"] = json::array();
  for (const auto& m : t.members) d["runs"].push_back(m.out.lexically_relative(plan.dir).generic_string());
  d["host"] = host_name();
  d["threads"] = threads;
  d["wall_time_s"] = wall_s;
  d["millviz_version"] = MILLVIZ_VERSION;
  d["git_revision"] = MILLVIZ_GIT_REVISION;
  return d.dump(2) + "\n";
}

// DIR/tasks/<index>/failed.json after a failure (its message is on stderr, the task's log, either way).
void write_failure(const fs::path& failed_file, const PlanTask& t, int index, int code, const char* what, double wall_s) {
  try {
    nlohmann::ordered_json f;
    f["task"] = index;
    f["digest"] = t.digest;
    f["status"] = code;
    f["message"] = what;
    f["host"] = host_name();
    f["wall_time_s"] = wall_s;
    write_file_atomic(failed_file, f.dump(2) + "\n");
  } catch (const std::exception&) {
  }
}
}  // namespace

int run_task(const EnsemblePlan& plan, int index, int threads, bool verbose, bool log_thread) {
  const PlanTask& t = plan.tasks.at(static_cast<std::size_t>(index));
  const fs::path dir = task_dir(plan, index), done_file = dir / "done.json", failed_file = dir / "failed.json";
  const int n = static_cast<int>(plan.tasks.size());
  if (auto d = read_marker(done_file, t)) {
    bool all = true;
    for (const auto& m : t.members) all = all && finished(m.out);
    if (all) {
      if (verbose) std::fprintf(stderr, "task %d of %d (%s): already done (%s)\n", index, n, task_label(t).c_str(), done_file.string().c_str());
      return (*d)["status"].get<int>();
    }
  }
  const auto t0 = Clock::now();
  try {
    ensure_writable_dir(dir);
    if (fs::exists(failed_file)) fs::remove(failed_file);  // an earlier attempt's
    TrajectoryStore store(plan.cache);
    const fs::path cache_file = store.file_for(t.members.front().scene);  // every member's: they share the trajectory
    if (verbose)
      std::fprintf(stderr, "task %d of %d (%s) on %s, %d thread(s); trajectory %s\n", index, n, task_label(t).c_str(),
                   host_name().c_str(), threads, cache_file.string().c_str());
    const int worst = run_members(plan, index, threads, verbose, log_thread, store);
    store.forget(cache_file);
    for (const auto& m : t.members)
      if (!finished(m.out)) throw std::runtime_error("run " + m.out.string() + " did not finish");
    if (!plan.keep_logs && fs::exists(cache_file)) TrajectoryStore::remove_entry(cache_file);  // its runs are written
    write_file_atomic(done_file, done_json(plan, index, worst, threads, seconds_since(t0)));  // last: the task is done
    if (verbose) std::fprintf(stderr, "task %d: done in %.1f s, status %d; %s\n", index, seconds_since(t0), worst, done_file.string().c_str());
    return worst;
  } catch (const std::exception& e) {
    const int code = exit_status_of(e);
    std::fprintf(stderr, "millviz: task %d: %s\n", index, e.what());
    write_failure(failed_file, t, index, code, e.what(), seconds_since(t0));
    return code;
  }
}

int task_command(const fs::path& dir, int index, int threads) {
  EnsemblePlan plan = load_plan(dir, false);
  const int n = static_cast<int>(plan.tasks.size());
  if (index < 0 || index >= n)
    throw SceneError("task index " + std::to_string(index) + " is out of range: " + (dir / "plan.json").string() + " has " +
                     std::to_string(n) + " task(s); accepted range: 0 <= index <= " + std::to_string(n - 1));
  load_task_scenes(plan, plan.tasks[static_cast<std::size_t>(index)]);
  return run_task(plan, index, threads > 0 ? threads : plan.threads, true);
}

std::vector<TaskState> task_states(const EnsemblePlan& p) {
  std::vector<TaskState> out;
  for (const auto& t : p.tasks) {
    TaskState s;
    s.index = t.index;
    const fs::path dir = task_dir(p, t.index), done_file = dir / "done.json";
    std::string why;
    if (auto d = read_marker(done_file, t)) {
      s.done = true;
      s.status = (*d)["status"].get<int>();
      s.build = d->value("millviz_version", std::string("?")) + " (" + d->value("git_revision", std::string("?")) + ")";
      for (const auto& m : t.members)
        if (s.done && !finished(m.out)) s.done = false, why = m.out.string() + " has no finished manifest (removed after the task was done?)";
    } else if (fs::exists(done_file)) {
      why = done_file.string() + " is not this plan's task " + std::to_string(t.index) + " (an older plan's, or damaged)";
    }
    if (!s.done) {
      if (auto f = read_marker(dir / "failed.json", t))
        why += std::string(why.empty() ? "" : "; ") + "failed with exit status " + std::to_string((*f)["status"].get<int>()) + ": " +
               f->value("message", std::string());
      const fs::path log = log_file(p, t.index);
      if (fs::exists(log)) {
        const std::string tail = log_tail(log, 3);
        why += std::string(why.empty() ? "" : "; ") + "log " + log.string() + (tail.empty() ? " is empty" : ": " + tail);
      }
      if (why.empty()) why = "no result: not run yet, or stopped before it finished (no " + done_file.string() + ", no log)";
      s.reason = "task " + std::to_string(t.index) + " (" + task_label(t) + "): " + why;
    }
    out.push_back(std::move(s));
  }
  return out;
}

Collected collect_plan(const EnsemblePlan& p) {
  Collected c;
  std::set<std::string> builds;
  for (auto& s : task_states(p)) {
    if (!s.done) c.missing.push_back(s);
    else if (s.status != kOk) c.status = s.status;
    if (s.done) builds.insert(s.build);
  }
  if (!c.missing.empty()) return c;
  if (builds.size() > 1) {  // the bits are those of one binary (docs/outputs.md "Trajectory cache, reaction replay and resumption"); say so, do not refuse
    std::string list;
    for (const auto& b : builds) list += (list.empty() ? "" : ", ") + b;
    std::fprintf(stderr, "millviz: note: the tasks of %s ran on %zu millviz builds (%s); bit-for-bit equality with a local run holds for one build only\n",
                 (p.dir / "plan.json").string().c_str(), builds.size(), list.c_str());
  }
  std::vector<EnsembleRow> rows;
  for (const auto& t : p.tasks)
    for (const auto& m : t.members) {
      rows.push_back(read_member(m.scene, m.run, m.reading, m.seed, m.out));
      c.members.push_back({m.run, m.reading, m.seed, m.out});
    }
  write_ensemble_outputs(rows, p.dir);
  c.rows = std::move(rows);
  c.complete = true;
  return c;
}

int collect_command(const fs::path& dir, bool resubmit, bool submit, const SlurmOverrides& over) {
  const auto t0 = Clock::now();
  const EnsemblePlan plan = load_plan(dir, true);
  SlurmOptions o;
  if (plan.slurm) o = *plan.slurm;
  else o.cpus_per_task = plan.threads;  // a plan made with --plan: its threads
  if (over.partition) o.partition = *over.partition;
  if (over.time) o.time = *over.time;
  if (over.cpus_per_task) o.cpus_per_task = *over.cpus_per_task;
  if (over.max_running) o.max_running = *over.max_running;
  if (resubmit) {
    check_slurm_options(o);
    sbatch_text(plan, o, {});  // checks the folder's path before anything is written
  }
  const Collected c = collect_plan(plan);
  if (c.complete) {
    std::printf("collect: %zu tasks, %zu runs in %.1f s; %s/ensemble_runs.csv, ensemble_summary.csv, ensemble_pooled.csv, ensemble.md\n",
                plan.tasks.size(), c.members.size(), seconds_since(t0), dir.string().c_str());
    if (resubmit) std::printf("collect: nothing to resubmit\n");
    return c.status;
  }
  std::fprintf(stderr, "millviz: collect: %zu of %zu tasks are not done; nothing written:\n", c.missing.size(), plan.tasks.size());
  for (const auto& s : c.missing) std::fprintf(stderr, "  %s\n", s.reason.c_str());
  std::vector<int> idx;
  for (const auto& s : c.missing) idx.push_back(s.index);
  std::fprintf(stderr, "missing task indices: %s\n", array_spec(idx).c_str());
  if (!resubmit) {
    std::fprintf(stderr, "run them with millviz task %s <index>, or on Slurm: millviz collect %s --resubmit --submit\n",
                 dir.string().c_str(), dir.string().c_str());
    return kRuntimeFailure;
  }
  ensure_writable_dir(dir / "logs");
  const fs::path f = dir / "resubmit.sbatch";
  SlurmExecutor slurm(f, [&](const std::vector<int>& jobs) {
    std::vector<int> tasks;
    for (int j : jobs) tasks.push_back(idx[static_cast<std::size_t>(j)]);
    return sbatch_text(plan, o, tasks);
  }, submit);
  slurm.run(std::vector<double>(idx.size(), 1.0), {});
  std::printf("collect: wrote %s (array %s)\n", f.string().c_str(), array_spec(idx).c_str());
  if (submit) {
    std::printf("slurm job %s submitted: %zu task(s), array %s; logs in %s/logs/; then: millviz collect %s\n", slurm.job_id().c_str(), idx.size(),
                array_spec(idx).c_str(), dir.string().c_str(), dir.string().c_str());
  } else {
    std::printf("submit it with: sbatch %s\n", f.string().c_str());
  }
  return kRuntimeFailure;  // the outputs are not collected yet
}

}  // namespace millviz
