"""ParaView's pvpython opens snapshots/snapshots.pvd of a small real run: the reader's time values are the
snapshots' simulated times (step x dt [s]), and at each time the data has the particles and the ball with
the point arrays id, kind, radius, alpha, velocity. Also shows why the .pvd lists .vtp files: ParaView's
collection reader has no reader for legacy .vtk, so a .pvd of the .vtk files gives no data.
Usage: pvpython paraview_pvd.py <millviz> <scratch folder>   (CTest label paraview, -DMILLVIZ_PARAVIEW_TESTS=ON)
"""
import json
import os
import shutil
import subprocess
import sys

from paraview import servermanager
from paraview.simple import OpenDataFile, UpdatePipeline

binary, tmp = sys.argv[1], sys.argv[2]
shutil.rmtree(tmp, ignore_errors=True)
os.makedirs(tmp)
scene = os.path.join(tmp, "pv-small.toml")
with open(scene, "w") as f:
    f.write('base = "run01"\n[charge]\nparticle_count = 300\n[reaction]\nrelaxation_periods = 0.5\n'
            "rate_constant_per_s = 2000\nalpha_min = 0.05\nmax_time_s = 0.08\n[output]\n"
            "snapshot_times_s = [0.0, 0.04, 0.06, 0.08]\nhistogram_times_s = []\n")
out = os.path.join(tmp, "out")
env = dict(os.environ, MILLVIZ_CACHE_DIR=os.path.join(tmp, "cache"))
subprocess.run([binary, "run", scene, "--out", out, "--no-progress", "--no-cache"], env=env, check=True)
manifest = json.load(open(os.path.join(out, "manifest.json")))
dt = next(float(p["value"]) for p in manifest["parameters"] if p["key"] == "integration.dt_s")
n = next(int(p["value"]) for p in manifest["parameters"] if p["key"] == "charge.particle_count")
sdir = os.path.join(out, "snapshots")
steps = sorted(int(f[5:-4]) for f in os.listdir(sdir) if f.endswith(".vtp"))
asked = [0.0, 0.04, 0.06, 0.08]  # the scene's snapshot times (above): the series must hold every one
want = [round(t / dt) * dt for t in asked]
errors = []
if steps != [round(t / dt) for t in asked]:
    errors.append("snapshot files at steps %s, the scene asks for times %s" % (steps, asked))
reader = OpenDataFile(os.path.join(sdir, "snapshots.pvd"))
if reader is None:
    print("FAIL: ParaView could not open snapshots.pvd")
    sys.exit(1)
got = list(reader.TimestepValues)
print("pvpython: %s, time values %s" % (reader.GetXMLName(), got))
if len(got) != len(want) or any(abs(a - b) > 1e-12 for a, b in zip(got, want)):
    errors.append("time values %s, expected step x dt = %s" % (got, want))
for t in want:
    UpdatePipeline(time=t, proxy=reader)
    data = servermanager.Fetch(reader)
    names = sorted(data.GetPointData().GetArrayName(i) for i in range(data.GetPointData().GetNumberOfArrays()))
    rng = data.GetPointData().GetArray("alpha").GetRange() if "alpha" in names else None
    print("  t = %g s: %d points, arrays %s, alpha range %s" % (t, data.GetNumberOfPoints(), names, rng))
    if data.GetNumberOfPoints() != n + 1:
        errors.append("t = %g s: %d points, expected %d" % (t, data.GetNumberOfPoints(), n + 1))
    if names != sorted(["id", "kind", "radius", "alpha", "velocity"]):
        errors.append("t = %g s: arrays %s" % (t, names))
# the same collection listing the legacy .vtk files: ParaView reads no data from it
legacy = os.path.join(sdir, "legacy-check.pvd")
with open(os.path.join(sdir, "snapshots.pvd")) as f:
    text = f.read().replace(".vtp", ".vtk")
with open(legacy, "w") as f:
    f.write(text)
lr = OpenDataFile(legacy)
try:
    UpdatePipeline(time=want[-1], proxy=lr)
    d = servermanager.Fetch(lr)
    npts = d.GetNumberOfPoints() if d is not None and hasattr(d, "GetNumberOfPoints") else 0
except Exception as e:  # noqa: BLE001
    npts = 0
    print("  .pvd of legacy .vtk files: %s" % e)
print("  .pvd of legacy .vtk files instead: %d points (ParaView's collection reader takes XML files only)" % npts)
os.remove(legacy)
if errors:
    for e in errors:
        print("FAIL: " + e)
    sys.exit(1)
print("OK")
