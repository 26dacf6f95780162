"""millviz from Python (docs/python.md): run folders and ensembles into pandas and numpy, scenes with keys
laid over them, runs, and the reaction replayed on a recorded trajectory.

Every file is read by millviz's own C++ readers (the module _millviz); this package only turns what they
give into DataFrames and arrays. Units are in the column names, as in the CSV files (docs/outputs.md).
numpy and pandas (Debian's python3-numpy, python3-pandas) are imported when first needed.
"""
import os as _os

from . import _millviz

__version__ = _millviz.__version__
SceneError = _millviz.SceneError
CorruptFileError = _millviz.CorruptFileError
UnstableSchemeError = _millviz.UnstableSchemeError

# The CSV files of a run folder, by the attribute of Run that holds each (docs/outputs.md "Output files (`out/<scene>/`)").
RUN_TABLES = {
    "alpha_cum": "alpha_cum.csv",
    "ignition": "ignition.csv",
    "impacts": "impacts.csv",
    "energy": "energy.csv",
    "compactness": "compactness.csv",
    "histograms": "x_histograms.csv",
}


_INTEGER_COLUMNS = {"seed", "ignited", "step", "steps", "wall"}


def _is_integer_column(name):
    return name.endswith("_id") or name.startswith("n_") or name in _INTEGER_COLUMNS


def _frame(path):
    """A CSV file of millviz as a DataFrame, columns in the file's order and named as there (with units);
    counts and ids (``*_id``, ``n_*``, seed, ...) as integers when every value is one (float64 otherwise:
    an empty cell is NaN)."""
    import numpy as np
    import pandas as pd
    names, cols = _millviz.read_csv(path)
    data = {}
    for n in names:
        c = cols[n]
        if isinstance(c, np.ndarray) and _is_integer_column(n) and np.all(np.isfinite(c)) and np.all(c == np.round(c)):
            c = c.astype(np.int64)
        data[n] = c
    return pd.DataFrame(data, columns=names)


class Run:
    """A finished run folder (millviz run, table1, figures, ensemble members).

    Attributes: ``dir``; ``manifest`` (dict: provenance, every resolved parameter with its unit, hashes,
    wall times, error indicators, reaction milestones); one DataFrame per CSV the run wrote
    (``alpha_cum``, ``ignition``, ``impacts``, ``energy``, ``compactness``, ``histograms``; None where the
    run did not write it); ``snapshot_steps`` (steps of its VTK snapshots)."""

    def __init__(self, path):
        self.dir = _os.fspath(path)
        manifest = _os.path.join(self.dir, "manifest.json")
        if not _os.path.exists(manifest):
            raise FileNotFoundError(f"{manifest}: no such file (not a run folder, or the run did not finish)")
        self.manifest = _millviz.read_json(manifest)
        for attr, name in RUN_TABLES.items():
            f = _os.path.join(self.dir, name)
            setattr(self, attr, _frame(f) if _os.path.exists(f) else None)
        snaps = _os.path.join(self.dir, "snapshots")
        self.snapshot_steps = sorted(int(n[5:14]) for n in _os.listdir(snaps)
                                     if n.startswith("snap_") and n.endswith(".vtk")) if _os.path.isdir(snaps) else []

    @property
    def parameters(self):
        """The run's resolved parameters as a DataFrame (key, value, unit), from its manifest."""
        import pandas as pd
        return pd.DataFrame(self.manifest["parameters"], columns=["key", "value", "unit"])

    def snapshot(self, step):
        """The snapshot at ``step`` as a dict: ``t_s``, ``positions_m`` and ``velocities_m_s`` (N x 3
        float64 arrays, particle ids as rows), ``alpha`` (N), ``ball_position_m``."""
        f = _os.path.join(self.dir, "snapshots", f"snap_{int(step):09d}.vtk")
        return _millviz.read_snapshot(f)

    def scene(self):
        """The scene the run was made with (checked against the manifest's input hash)."""
        name, source = self.manifest["scene"], self.manifest["scene_source"]
        s = Scene.load(name if source.startswith("scenes/") and name in _millviz.embedded_scene_names() else source)
        if s.input_hash != self.manifest["input_hash"]:
            raise SceneError(f"{self.dir}: the scene {source} has changed since the run (input hash differs)")
        return s

    def trajectory(self, threads=1):
        """The run's cached trajectory (its manifest's trajectory.file), for replays."""
        return Trajectory.load(self.manifest["trajectory"]["file"], self.scene(), threads)

    def __repr__(self):
        return f"millviz.Run({self.dir!r}: {self.manifest.get('scene')}, {self.manifest.get('end_reason')})"


def load_run(path):
    """A run folder (``out/run01``) as a Run."""
    return Run(path)


class Ensemble:
    """An ensemble folder (millviz ensemble, collect): ``runs`` (ensemble_runs.csv, one row per seed and
    run), ``summary`` (ensemble_summary.csv), ``pooled`` (ensemble_pooled.csv), ``claims`` (the claims
    module's rows, claims.json, as a list of dicts) and ``claims_table`` (one row per claim, reading and
    definition)."""

    def __init__(self, path):
        self.dir = _os.fspath(path)
        for attr in ("runs", "summary", "pooled"):
            f = _os.path.join(self.dir, f"ensemble_{attr}.csv")
            if not _os.path.exists(f):
                raise FileNotFoundError(f"{f}: no such file (run or collect the ensemble first)")
            setattr(self, attr, _frame(f))
        c = _os.path.join(self.dir, "claims.json")
        self.claims = _millviz.read_json(c) if _os.path.exists(c) else []

    @property
    def claims_table(self):
        import pandas as pd
        rows = []
        for r in self.claims:
            for v in r["values"]:
                rows.append({"id": r["id"], "claim": r["claim"], "reading": r["reading"], "definition": v["definition"],
                             "primary": v["primary"], "value": v["text"], "verdict": v["verdict"]})
        return pd.DataFrame(rows)

    def member(self, reading, seed, run):
        """One member's run folder as a Run."""
        return Run(_os.path.join(self.dir, "runs", reading, f"seed{int(seed)}", run))


def load_ensemble(path):
    """An ensemble folder (``out/ensemble``) as an Ensemble."""
    return Ensemble(path)


class Study:
    """A study folder (millviz study, docs/studies.md): ``table`` (study.csv, one row per point, claim,
    reading and definition: the median over seeds ``value``, its interval ``lo``/``hi``, ``verdict``),
    ``info`` (study.json: millviz version, binary, every point's keys and folder), ``points`` (the point
    names) and ``point(name)``, a point's ensemble as an Ensemble."""

    def __init__(self, path):
        self.dir = _os.fspath(path)
        f = _os.path.join(self.dir, "study.csv")
        if not _os.path.exists(f):
            raise FileNotFoundError(f"{f}: no such file (run millviz study first; with --slurm, run it again once the jobs ran)")
        self.table = _frame(f)
        self.info = _millviz.read_json(_os.path.join(self.dir, "study.json"))

    @property
    def points(self):
        return [p["name"] for p in self.info["points"]]

    def point(self, name):
        """One point's ensemble (DIR/points/<name>) as an Ensemble."""
        if name not in self.points:
            raise KeyError(f"{name}: not a point of {self.dir} (its points: {', '.join(self.points)})")
        return Ensemble(_os.path.join(self.dir, "points", name))


def load_study(path):
    """A study folder (``out/study/<file stem>``) as a Study."""
    return Study(path)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        r = repr(v)
        return r if any(c in r for c in ".eEn") else r + ".0"
    if isinstance(v, str):
        import json
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"scene key value {v!r}: use a number, true/false, text or a list")


def _flatten(keys, prefix=""):
    for k, v in keys.items():
        full = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from _flatten(v, full)
        else:
            yield full, v


class Scene:
    """A scene: an embedded name (``run01``) or a .toml file, with keys laid over it from Python.

    ``Scene.load("run01").with_keys({"reaction.ignition_gap_m": 3e-4})`` or nested
    ``{"reaction": {"ignition_gap_m": 3e-4}}``: validated by the scene schema (docs/scenes.md); a bad
    key or value raises SceneError with the message millviz gives, naming "with_keys" and the line of the
    keys' TOML text (``keys_text``)."""

    def __init__(self, core, keys=None):
        self._core = core
        self._keys = dict(keys or {})

    @staticmethod
    def load(name_or_path):
        return Scene(_millviz.Scene.load(_os.fspath(name_or_path)))

    def with_keys(self, keys):
        merged = dict(self._keys)
        merged.update(dict(_flatten(keys)))
        sections = {}
        for full, v in merged.items():
            if "." not in full:
                raise SceneError(f"with_keys: key {full!r} has no section (e.g. 'reaction.ignition_gap_m')")
            sec, key = full.rsplit(".", 1)
            sections.setdefault(sec, []).append(f"{key} = {_toml_value(v)}")
        text = "".join(f"[{sec}]\n" + "\n".join(lines) + "\n" for sec, lines in sections.items())
        return Scene(_millviz.Scene.load(self._core.base, text), merged)

    name = property(lambda self: self._core.name)
    keys_text = property(lambda self: self._core.keys_text, doc="the TOML text of the keys laid over the base")
    text = property(lambda self: self._core.text, doc="a scene file that is this scene")
    mechanical_input_hash = property(lambda self: self._core.mechanical_input_hash)
    input_hash = property(lambda self: self._core.input_hash)

    @property
    def parameters(self):
        """Every resolved parameter as a dict key -> (value text, unit), as in a run's manifest."""
        return {k: (v, u) for k, v, u in self._core.parameters}

    def __repr__(self):
        extra = f" with {self._keys}" if self._keys else ""
        return f"millviz.Scene({self._core.base!r}{extra})"


def run(scene, out=None, threads=1, t_end=None, cache=True, progress=None, record_d_ig=()):
    """Runs a scene (a Scene or a name/path) through millviz's run pipeline into ``out`` (default
    out/<scene>), as ``millviz run`` does; the GIL is released while it runs, so other Python threads go
    on. ``progress(t_s, horizon_s)`` is called about twice a second while the mechanics are simulated.
    Returns a dict (status, end_reason, t at alpha_cum 0.1/0.5/0.9 [s], final alpha_cum, ignited, wall
    time [s], out); load the folder with load_run(result["out"]). ``record_d_ig`` [m]: more d_ig values for
    the trajectory's proximity log, so that its replays can take them (Trajectory.replay)."""
    if not isinstance(scene, Scene):
        scene = Scene.load(scene)
    return _millviz.run(scene._core, "" if out is None else _os.fspath(out), int(threads),
                        -1.0 if t_end is None else float(t_end), bool(cache), progress, [float(d) for d in record_d_ig])


class Trajectory:
    """A recorded trajectory (a cache file, e.g. a run manifest's trajectory.file) and its scene.

    ``replay(k=..., d_ig=..., alpha_min=...)`` replays the reaction on it exactly as millviz run does
    (the same ignition times bit for bit): a dict with ``t_s`` and ``alpha_cum`` (numpy, the alpha_cum.csv
    grid), ``t_ig_s`` (per particle id, inf: never), ``order`` (ids in ignition order), ``ignited``,
    t at alpha_cum 0.1/0.5/0.9 [s] (None: not reached), ``decided`` (False: the trajectory ends before the
    run's end is known; the curve then stops where it does). d_ig must be one of ``thresholds_m``."""

    def __init__(self, core, scene):
        self._core, self.scene = core, scene

    @staticmethod
    def load(file, scene, threads=1):
        if not isinstance(scene, Scene):
            scene = Scene.load(scene)
        return Trajectory(_millviz.Trajectory.load(_os.fspath(file), scene._core, int(threads)), scene)

    file = property(lambda self: self._core.file)
    steps = property(lambda self: self._core.steps)
    t_end_s = property(lambda self: self._core.t_end_s, doc="[s] simulated time recorded")
    thresholds_m = property(lambda self: list(self._core.thresholds_m), doc="[m] the d_ig values a replay can take")

    def replay(self, k=None, d_ig=None, alpha_min=None):
        return self._core.replay(k, d_ig, alpha_min)


def cache_dir():
    """The trajectory cache folder (MILLVIZ_CACHE_DIR, else XDG_CACHE_HOME/millviz, else ~/.cache/millviz)."""
    return _millviz.cache_dir()


__all__ = ["load_run", "load_ensemble", "Run", "Ensemble", "Scene", "run", "Trajectory", "cache_dir",
           "SceneError", "CorruptFileError", "UnstableSchemeError", "__version__"]
