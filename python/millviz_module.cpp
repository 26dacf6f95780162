// The compiled part of the Python module `millviz` (docs/python.md): the C++ readers of every run file
// (one reader per format: output/run_folder.h, validation/claims.h), scenes loaded and validated by the
// scene schema, runs through run_scene (runs/run.h) with the GIL released, and trajectories with the
// reaction replayed on them exactly as `millviz run` does (runs/pipeline.h replay_run). The Python side
// (python/millviz/__init__.py) only turns these into pandas and numpy objects.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "claims.h"
#include "io.h"
#include "pipeline.h"
#include "run.h"
#include "run_folder.h"
#include "scene.h"
#include "serial.h"
#include "simulation.h"
#include "trajectory.h"
#include "trajectory_store.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace millviz;

namespace {

// A numpy array that owns `v`'s buffer (moved, not copied), of the given shape.
template <class T>
py::array_t<T> owned(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule free_it(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, heap->data(), free_it);
}
template <class T>
py::array_t<T> owned(std::vector<T>&& v) {
  const auto n = static_cast<py::ssize_t>(v.size());
  return owned(std::move(v), {n});
}

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(to_python(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(it.value());
      return d;
    }
    default: return py::none();
  }
}

// A JSON file of millviz (manifest.json, claims.json, plan.json) as Python objects.
py::object read_json(const std::string& path) {
  if (!fs::exists(path)) throw std::runtime_error(path + ": no such file");
  try {
    return to_python(nlohmann::json::parse(read_file(path)));
  } catch (const nlohmann::json::parse_error& e) {
    throw CorruptFileError(path + ": not valid JSON (" + e.what() + ")");
  }
}

// A run CSV file by its header (CsvTable): (column names in order, {name: float64 array or list of text}).
py::tuple read_csv(const std::string& path) {
  const CsvTable t = read_csv_table(path);
  py::list names;
  py::dict cols;
  for (const auto& name : t.header()) {
    names.append(name);
    try {
      cols[py::str(name)] = owned(t.column(name));
    } catch (const std::exception&) {  // not numbers: text (e.g. impacts.csv's wall, table1.csv's end_reason)
      cols[py::str(name)] = py::cast(t.text_column(name));
    }
  }
  return py::make_tuple(names, cols);
}

// A snapshot file (legacy VTK of the run folder): time, positions and velocities (N x 3, float64), alpha.
py::dict read_snapshot(const std::string& path) {
  SnapshotFile s = read_vtk_snapshot(path);
  const auto n = static_cast<py::ssize_t>(s.alpha.size());
  py::dict d;
  d["t_s"] = s.t_s;
  d["positions_m"] = owned(std::move(s.positions_m), {n, 3});
  d["velocities_m_s"] = owned(std::move(s.velocities_m_s), {n, 3});
  std::vector<double> alpha(s.alpha.begin(), s.alpha.end());
  d["alpha"] = owned(std::move(alpha));
  d["ball_position_m"] = std::vector<double>(s.ball_position_m.begin(), s.ball_position_m.end());
  return d;
}

// A scene and where it came from: an embedded name or a file, and keys laid over it from Python.
struct PyScene {
  std::string base;  // embedded name or file path
  std::string keys;  // TOML text of the keys over it ("" for none)
  Scene scene;
};

PyScene load_py_scene(const std::string& base, const std::string& keys) {
  PyScene p{base, keys, {}};
  if (keys.empty()) {
    p.scene = load_scene(base);
  } else if (find_embedded_scene(base)) {
    p.scene = load_scene_over(base, SceneText{"with_keys", keys}, base);  // messages name "with_keys:<line>"
  } else {
    const Scene b = load_scene(base);  // its own messages first
    p.scene = parse_scene(SceneText{"with_keys", "base = \"" + fs::absolute(base).string() + "\"\n" + keys});
    p.scene.name = b.name;
  }
  return p;
}

// The text of a scene file that is this scene (for run_scene and for the record in the run folder).
std::string scene_file_text(const PyScene& s) {
  const std::string base = find_embedded_scene(s.base) ? s.base : fs::absolute(s.base).string();
  return "base = \"" + base + "\"\n" + s.keys;
}

py::dict run_py(const PyScene& s, const std::string& out, int threads, double t_end, bool cache, const py::object& progress,
               std::vector<double> record_d_ig) {
  RunRequest r;
  if (!record_d_ig.empty()) {  // the log's thresholds: these, and those run would record anyway (the scene's own is added)
    for (double d : record_d_ig)
      if (!(d > 0 && d <= 0.01)) throw SceneError("run: record_d_ig " + fmt(d) + " is out of range; accepted range: 0 < value <= 0.01 [m]");
    for (double d : shared_proximity_thresholds(s.scene)) record_d_ig.push_back(d);
    std::sort(record_d_ig.begin(), record_d_ig.end());
    record_d_ig.erase(std::unique(record_d_ig.begin(), record_d_ig.end()), record_d_ig.end());
    r.thresholds_m = record_d_ig;
  }
  r.out_dir = out.empty() ? fs::path("out") / s.scene.name : fs::path(out);
  if (s.keys.empty()) {
    r.scene_arg = s.base;
  } else {
    ensure_writable_dir(r.out_dir);
    const fs::path f = r.out_dir / (s.scene.name + ".toml");
    write_file_atomic(f, scene_file_text(s));
    r.scene_arg = f.string();
  }
  r.threads = threads, r.t_end_s = t_end, r.verbose = false, r.progress = false;
  if (!progress.is_none())
    r.on_progress = [progress](double t, double horizon) {
      py::gil_scoped_acquire gil;
      progress(t, horizon);
    };
  TrajectoryStore store(cache ? TrajectoryStore::default_dir() : fs::path());
  r.store = &store;
  RunSummary sum;
  {
    py::gil_scoped_release release;
    sum = run_scene(r);
  }
  py::dict d;
  d["scene"] = sum.scene, d["status"] = sum.status, d["end_reason"] = sum.end_reason, d["trajectory"] = sum.source;
  d["out"] = r.out_dir.string(), d["alpha_cum_final"] = sum.alpha_cum_final, d["ignited"] = sum.ignited, d["wall_s"] = sum.wall_s;
  auto t_or_none = [](double t) { return t >= 0 ? py::object(py::float_(t)) : py::none(); };
  d["t_alpha_cum_0.1_s"] = t_or_none(sum.t01), d["t_alpha_cum_0.5_s"] = t_or_none(sum.t05), d["t_alpha_cum_0.9_s"] = t_or_none(sum.t09);
  return d;
}

// A trajectory file with the scene it was recorded for.
struct PyTrajectory {
  Scene scene;
  std::unique_ptr<Trajectory> traj;
  std::string file;
};

PyTrajectory load_trajectory(const std::string& file, const PyScene& s, int threads) {
  if (!fs::exists(file)) throw SceneError(file + ": no such trajectory file (a run's manifest names its file: trajectory.file)");
  PyTrajectory t{s.scene, nullptr, file};
  py::gil_scoped_release release;
  t.traj = Trajectory::load(file, s.scene, threads);
  return t;
}

py::dict replay_py(const PyTrajectory& t, py::object k, py::object d_ig, py::object alpha_min) {
  Scene s = t.scene;
  if (!k.is_none()) s.rate_constant_per_s = k.cast<double>();
  if (!d_ig.is_none()) s.ignition_gap_m = d_ig.cast<double>();
  if (!alpha_min.is_none()) s.alpha_min = alpha_min.cast<double>();
  if (!(s.rate_constant_per_s > 0) || !(s.alpha_min >= 0 && s.alpha_min < 0.5))
    throw SceneError("replay: k must be > 0 [1/s] and alpha_min in 0 <= value < 0.5 [-]");
  const auto& th = t.traj->needs().thresholds_m;
  if (std::find(th.begin(), th.end(), s.ignition_gap_m) == th.end()) {
    std::string list;
    for (double d : th) list += (list.empty() ? "" : ", ") + fmt(d);
    throw SceneError("replay: d_ig = " + fmt(s.ignition_gap_m) + " m is not in this trajectory's proximity log; it can answer d_ig = " +
                     (list.empty() ? std::string("none (recorded without the reaction)") : list) +
                     " m (a run with that d_ig records it: millviz run with [reaction] ignition_gap_m)");
  }
  ReplayedRun r;
  {
    py::gil_scoped_release release;
    r = replay_run(*t.traj, s);
  }
  if (!r.replay.log_sufficient) throw SceneError("replay: the proximity log starts after this parameter set's first ignition");
  const ReactionResult& rr = r.replay.result;
  py::dict d;
  std::vector<double> tg(r.curve.t_s.begin(), r.curve.t_s.end()), ac(r.curve.alpha_cum.begin(), r.curve.alpha_cum.end());
  d["t_s"] = owned(std::move(tg));
  d["alpha_cum"] = owned(std::move(ac));
  d["t_ig_s"] = owned(std::vector<double>(rr.t_ig));
  std::vector<std::int64_t> order(rr.order.begin(), rr.order.end());
  d["order"] = owned(std::move(order));
  d["ignited"] = rr.ignited_count();
  d["end_step"] = r.end_step;
  d["decided"] = r.end_step >= 0;
  auto t_or_none = [](double v) { return v >= 0 ? py::object(py::float_(v)) : py::none(); };
  d["t_alpha_cum_0.1_s"] = t_or_none(r.curve.t01_s), d["t_alpha_cum_0.5_s"] = t_or_none(r.curve.t05_s);
  d["t_alpha_cum_0.9_s"] = t_or_none(r.curve.t09_s), d["alpha_cum_final"] = r.curve.final_alpha_cum;
  d["k_per_s"] = s.rate_constant_per_s, d["d_ig_m"] = s.ignition_gap_m, d["alpha_min"] = s.alpha_min;
  return d;
}

py::list parameters(const Scene& s) {
  py::list l;
  for (const auto& p : resolved_parameters(s)) l.append(py::make_tuple(p.key, p.value, p.unit));
  return l;
}

}  // namespace

PYBIND11_MODULE(_millviz, m) {
  m.doc() = "millviz's C++ core (docs/python.md); use the package millviz";
  m.attr("__version__") = MILLVIZ_VERSION;
  py::register_exception<SceneError>(m, "SceneError", PyExc_ValueError);
  py::register_exception<CorruptFileError>(m, "CorruptFileError", PyExc_ValueError);
  py::register_exception<UnstableSchemeError>(m, "UnstableSchemeError", PyExc_ValueError);
  m.def("read_csv", &read_csv, "a run CSV file by its header: (names, {name: array or list})");
  m.def("read_json", &read_json, "a millviz JSON file as Python objects");
  m.def("read_snapshot", &read_snapshot, "a legacy VTK snapshot of a run folder");
  m.def("embedded_scene_names", &embedded_scene_names);
  m.def("cache_dir", [] { return TrajectoryStore::default_dir().string(); });
  py::class_<PyScene>(m, "Scene")
      .def_static("load", &load_py_scene, py::arg("base"), py::arg("keys") = "")
      .def_property_readonly("base", [](const PyScene& s) { return s.base; })
      .def_property_readonly("keys_text", [](const PyScene& s) { return s.keys; })
      .def_property_readonly("name", [](const PyScene& s) { return s.scene.name; })
      .def_property_readonly("parameters", [](const PyScene& s) { return parameters(s.scene); })
      .def_property_readonly("mechanical_input_hash", [](const PyScene& s) { return mechanical_input_hash(s.scene); })
      .def_property_readonly("input_hash", [](const PyScene& s) { return full_input_hash(s.scene); })
      .def_property_readonly("text", &scene_file_text);
  m.def("run", &run_py, py::arg("scene"), py::arg("out") = "", py::arg("threads") = 1, py::arg("t_end") = -1.0,
        py::arg("cache") = true, py::arg("progress") = py::none(), py::arg("record_d_ig") = std::vector<double>{});
  py::class_<PyTrajectory>(m, "Trajectory")
      .def_static("load", &load_trajectory, py::arg("file"), py::arg("scene"), py::arg("threads") = 1)
      .def_property_readonly("file", [](const PyTrajectory& t) { return t.file; })
      .def_property_readonly("steps", [](const PyTrajectory& t) { return t.traj->steps(); })
      .def_property_readonly("t_end_s", [](const PyTrajectory& t) { return t.traj->steps() * t.scene.dt_s; })
      .def_property_readonly("thresholds_m", [](const PyTrajectory& t) { return t.traj->needs().thresholds_m; })
      .def("replay", &replay_py, py::arg("k") = py::none(), py::arg("d_ig") = py::none(), py::arg("alpha_min") = py::none());
}
