"""The Python module against the CLI's outputs (docs/python.md): the same numbers as the CSV files (read
here independently with the csv module), the replay bit for bit, the errors, the GIL released."""
import csv
import json
import math
import os
import pathlib
import threading
import time

import numpy as np
import pytest

import millviz

HERE = pathlib.Path(__file__).resolve().parent


def csv_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def as_float(cell):
    return float(cell) if cell != "" else math.nan


def test_version_is_the_binarys(cli):
    import subprocess
    out = subprocess.run([cli, "--version"], capture_output=True, text=True, check=True).stdout.strip()
    assert out.endswith(millviz.__version__)


@pytest.mark.parametrize("table", sorted(millviz.RUN_TABLES))
def test_load_run_tables_equal_the_csv_files(cli_run, table):
    run = millviz.load_run(cli_run)
    name = millviz.RUN_TABLES[table]
    df = getattr(run, table)
    if not (cli_run / name).exists():
        assert df is None
        return
    header, rows = csv_columns(cli_run / name)
    assert list(df.columns) == header
    assert len(df) == len(rows)
    for j, col in enumerate(header):
        values = df[col].to_numpy()
        if values.dtype.kind in "fi":
            expect = np.array([as_float(r[j]) for r in rows])
            assert np.array_equal(values.astype(float), expect, equal_nan=True), col
        else:
            assert list(values) == [r[j] for r in rows], col


def test_manifest_and_parameters(cli_run):
    run = millviz.load_run(cli_run)
    with open(cli_run / "manifest.json") as f:
        assert run.manifest == json.load(f)
    p = run.parameters
    assert p.set_index("key").loc["charge.particle_count", "value"] == "1000"
    assert run.scene().input_hash == run.manifest["input_hash"]


def test_snapshot_arrays(cli_run):
    run = millviz.load_run(cli_run)
    # the scene's times (0, 0.1, 0.2, 0.3 s) and the 9 spread over the run ([output] snapshot_count)
    steps = run.snapshot_steps
    assert steps == sorted(set(steps)) and {0, 20000, 40000, 60000} <= set(steps) and len(steps) >= 9
    s = run.snapshot(40000)
    assert s["positions_m"].shape == (1000, 3) and s["velocities_m_s"].shape == (1000, 3)
    assert s["positions_m"].dtype == np.float64 and s["alpha"].shape == (1000,)
    text = (cli_run / "snapshots" / "snap_000040000.vtk").read_text().split("\n")
    first = text[text.index(next(l for l in text if l.startswith("POINTS"))) + 1].split()
    assert list(s["positions_m"][0]) == [float(v) for v in first]
    assert s["t_s"] == pytest.approx(0.2)


def test_replay_is_the_runs_bit_for_bit(cli_run):
    run = millviz.load_run(cli_run)
    tr = run.trajectory()
    r = tr.replay()
    assert np.array_equal(r["t_s"], run.alpha_cum["t_s"].to_numpy())
    assert np.array_equal(r["alpha_cum"], run.alpha_cum["alpha_cum"].to_numpy())
    ig = run.ignition
    assert r["ignited"] == len(ig) > 500
    for pid, t in zip(ig["particle_id"], ig["t_ig_s"]):
        assert r["t_ig_s"][pid] == t  # the CSV holds the shortest text that reads back as the same double
    assert r["t_alpha_cum_0.5_s"] == run.manifest["reaction"]["t_alpha_cum_0.5_s"]


def test_replay_refuses_a_d_ig_the_log_cannot_answer(cli_run):
    tr = millviz.load_run(cli_run).trajectory()
    assert tr.thresholds_m == [7e-04]  # no embedded scene shares this trajectory: its own d_ig only
    with pytest.raises(millviz.SceneError, match=r"d_ig = 3e-04 m is not in this trajectory's proximity log; it can answer d_ig = 7e-04 m"):
        tr.replay(d_ig=3e-4)
    slower = tr.replay(k=68.45)
    assert slower["k_per_s"] == 68.45 and slower["d_ig_m"] == 7e-4
    fast = tr.replay()
    assert slower["alpha_cum_final"] < fast["alpha_cum_final"]  # k ten times smaller: less converted by 0.3 s


def test_scene_keys_errors_name_the_key_and_line():
    s = millviz.Scene.load("run01")
    with pytest.raises(millviz.SceneError, match=r"with_keys:2: key \[reaction\] alpha_min = 0.7 leaves an empty ignition window"):
        s.with_keys({"reaction": {"alpha_min": 0.7}})
    with pytest.raises(millviz.SceneError, match=r"with_keys:2: unknown key \[vial\] radius_mm; known keys here: length_m, radius_m"):
        s.with_keys({"vial.radius_mm": 0.02})
    with pytest.raises(millviz.SceneError, match=r"out of range; accepted range: 0 <= value <= 200000"):
        s.with_keys({"charge.particle_count": -1})
    v = s.with_keys({"reaction.ignition_gap_m": 3e-4}).with_keys({"integration": {"seed": 4}})
    assert v.parameters["reaction.ignition_gap_m"] == ("3e-04", "m")
    assert v.parameters["integration.seed"] == ("4", "-")
    assert v.mechanical_input_hash != s.mechanical_input_hash  # the seed moves bodies, d_ig does not
    assert s.with_keys({"reaction.ignition_gap_m": 3e-4}).mechanical_input_hash == s.mechanical_input_hash


def test_python_run_writes_what_the_cli_writes(cli_run, scratch):
    scene = millviz.Scene.load(str(HERE / "small.toml"))
    r = millviz.run(scene, out=scratch / "py_small", cache=False)
    assert r["status"] == 0
    for name in ("alpha_cum.csv", "ignition.csv", "impacts.csv", "compactness.csv", "x_histograms.csv"):
        assert (scratch / "py_small" / name).read_bytes() == (cli_run / name).read_bytes(), name


def test_run_releases_the_gil(scratch):
    scene = millviz.Scene.load("run01").with_keys({"charge.particle_count": 1000, "reaction.max_time_s": 0.25,
                                                   "integration.seed": 3})
    calls, ticks, done = [], [0], threading.Event()

    def work():
        millviz.run(scene, out=scratch / "gil", cache=False, progress=lambda t, h: calls.append((t, h)))
        done.set()

    th = threading.Thread(target=work)
    th.start()
    while not done.is_set():  # Python keeps running beside the run
        ticks[0] += 1
        time.sleep(0.001)
    th.join()
    assert ticks[0] > 100, "the main thread did not run while millviz.run worked"
    assert calls and all(0 <= t <= h + 1e-9 for t, h in calls) and calls[-1][1] == pytest.approx(0.25)


def test_record_d_ig_and_a_sweep(scratch):
    scene = millviz.Scene.load(str(HERE / "small.toml"))
    r = millviz.run(scene, out=scratch / "sweep", record_d_ig=[2e-4, 4e-4])
    tr = millviz.load_run(r["out"]).trajectory()
    assert tr.thresholds_m == [2e-04, 4e-04, 7e-04]
    t05 = [tr.replay(d_ig=d)["t_alpha_cum_0.5_s"] for d in tr.thresholds_m]
    reached = [t for t in t05 if t is not None]
    assert reached == sorted(reached, reverse=True)  # a larger d_ig spreads at least as fast here
    with pytest.raises(millviz.SceneError, match="record_d_ig 0.5 is out of range"):
        millviz.run(scene, out=scratch / "bad", record_d_ig=[0.5])


def test_load_ensemble(scratch, cli):
    import subprocess
    out = scratch / "ens"
    subprocess.run([cli, "ensemble", str(HERE / "small.toml"), "--seeds", "2", "--out", str(out), "--no-progress"],
                   check=True, env=dict(os.environ), stdout=subprocess.DEVNULL)
    e = millviz.load_ensemble(out)
    header, rows = csv_columns(out / "ensemble_runs.csv")
    assert list(e.runs.columns) == header and len(e.runs) == len(rows) == 2
    assert sorted(e.runs["seed"].tolist()) == [1, 2]
    assert e.runs["seed"].dtype.kind == "i"
    with open(out / "claims.json") as f:
        assert e.claims == json.load(f)
    assert set(e.claims_table.columns) >= {"claim", "reading", "definition", "primary", "verdict"}
    m = e.member("design", 2, "small")
    assert m.manifest["parameters"]


def test_load_study(scratch, cli):
    import subprocess
    study = scratch / "study.toml"
    study.write_text('description = "a one-point study"\nruns = ["%s"]\nseeds = 1\n'
                     '[vary]\n"contacts.target.ball_wall.restitution" = [0.5]\n'
                     '[fixed]\n"contacts.target.ball_wall.contact_time_s" = 1.4e-4\n'
                     '[[claims]]\nid = "restitution"\nexplains = "agrees"\n' % (HERE / "small.toml"))
    out = scratch / "study"
    subprocess.run([cli, "study", str(study), "--out", str(out), "--no-progress"], check=True, env=dict(os.environ),
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    s = millviz.load_study(out)
    header, rows = csv_columns(out / "study.csv")
    assert list(s.table.columns) == header and len(s.table) == len(rows) >= 1
    assert set(s.table["claim"]) == {"restitution"}
    assert s.points == ["p01"]
    assert s.info["points"][0]["label"] == "contacts.target.ball_wall.restitution = 0.5"
    e = s.point("p01")
    assert len(e.runs) == 1
    with pytest.raises(KeyError):
        s.point("p02")
