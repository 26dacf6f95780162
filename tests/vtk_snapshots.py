#!/usr/bin/env python3
"""The snapshots of a small real run read with VTK's own readers (Debian python3-vtk9).

Runs a 1000-particle scene (0.1 s, a fast reaction that spreads) with the reaction, then:
  - every snapshots/snap_<step>.vtk is read by vtkPolyDataReader (legacy) and every snap_<step>.vtp by
    vtkXMLPolyDataReader: point count (particles + ball), the point arrays id, kind, radius, alpha,
    velocity (names, types, components), and both files give the same values;
  - values against the run's own data: radius against the manifest's parameters, kind and id, alpha
    against Eq. (2) evaluated from ignition.csv, every point inside the vial, and the particles' x
    binned as x_histograms.csv (taken at the snapshot times) bin for bin;
  - snapshots/snapshots.pvd lists every .vtp once, in time order, with timestep = step x dt [s].
Usage: vtk_snapshots.py <millviz> <scratch folder> [--check-only DIR]
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError as e:  # the test needs the Debian package, it does not skip without it
    print("FAIL: cannot import vtk (%s); install python3-vtk9 and python3-numpy (scripts/install-deps.sh) and run with /usr/bin/python3" % e)
    sys.exit(1)

errors = []


def fail(msg):
    errors.append(msg)
    print("FAIL: " + msg)


def params(manifest):
    return {p["key"]: p["value"] for p in manifest["parameters"]}


def read_legacy(path):
    r = vtk.vtkPolyDataReader()
    r.SetFileName(path)
    r.ReadAllScalarsOn()
    r.ReadAllVectorsOn()
    r.Update()
    if r.GetErrorCode() != 0:
        fail("%s: vtkPolyDataReader error code %d" % (path, r.GetErrorCode()))
    return r.GetOutput()


def read_xml(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode() != 0:
        fail("%s: vtkXMLPolyDataReader error code %d" % (path, r.GetErrorCode()))
    return r.GetOutput()


def arrays(poly, path, want_alpha):
    pd = poly.GetPointData()
    got = {pd.GetArrayName(i): pd.GetArray(i) for i in range(pd.GetNumberOfArrays())}
    want = {"id": 1, "kind": 1, "radius": 1, "velocity": 3}
    if want_alpha:
        want["alpha"] = 1
    for name, comps in want.items():
        if name not in got:
            fail("%s: no point array '%s' (has %s)" % (path, name, sorted(got)))
            continue
        if got[name].GetNumberOfComponents() != comps:
            fail("%s: '%s' has %d components, expected %d" % (path, name, got[name].GetNumberOfComponents(), comps))
    return {k: vtk_to_numpy(v) for k, v in got.items()}


def check(out):
    manifest = json.load(open(os.path.join(out, "manifest.json")))
    p = params(manifest)
    n = int(p["charge.particle_count"])
    dt = float(p["integration.dt_s"])
    r_p = 0.5 * float(p["charge.particle_diameter_m"])
    r_b = 0.5 * float(p["charge.ball_diameter_m"])
    R, L = float(p["vial.radius_m"]), float(p["vial.length_m"])
    k, n_av = float(p["reaction.rate_constant_per_s"]), float(p["reaction.avrami_exponent"])
    t_ig = [math.inf] * n
    with open(os.path.join(out, "ignition.csv")) as f:
        for row in csv.DictReader(f):
            t_ig[int(row["particle_id"])] = float(row["t_ig_s"])
    hist = {}
    with open(os.path.join(out, "x_histograms.csv")) as f:
        for row in csv.DictReader(f):
            hist.setdefault(float(row["t_s"]), []).append((float(row["x_lo_m"]), float(row["x_hi_m"]), int(row["count"])))
    sdir = os.path.join(out, "snapshots")
    vtks = sorted(f for f in os.listdir(sdir) if f.endswith(".vtk"))
    vtps = sorted(f for f in os.listdir(sdir) if f.endswith(".vtp"))
    if not vtks:
        fail("no snapshots in " + sdir)
    if [f[:-4] for f in vtks] != [f[:-4] for f in vtps]:
        fail("the .vtk and .vtp snapshots differ: %s against %s" % (vtks, vtps))
    # exactly the snapshots the scene asks for within the simulated time, and [output] snapshot_count more
    # evenly spaced from 0 to the end: each the nearest of the candidates at every 1/128 of the horizon
    asked = [float(x) for x in p["output.snapshot_times_s"].split(",") if x.strip()]
    t_sim = manifest["simulated_time_s"]
    want = {round(t / dt) for t in asked if t <= t_sim + 0.5 * dt}
    count, end = int(p["output.snapshot_count"]), manifest["steps"]
    total = round(float(p["reaction.max_time_s"]) / dt)
    candidates = [c for c in (round(total * k / 128) for k in range(129)) if c <= end]
    for j in range(count):
        target = end * j / (count - 1) if count > 1 else end
        want.add(min(candidates, key=lambda c: (abs(c - target), c)))
    want_steps = sorted(want)
    got_steps = sorted(int(f[len("snap_"):-4]) for f in vtks)
    if got_steps != want_steps:
        fail("snapshots at steps %s, the scene asks for %s (times %s within %g s)" % (got_steps, want_steps, asked, t_sim))
    kinetic = {}
    with open(os.path.join(out, "energy.csv")) as f:
        for row in csv.DictReader(f):
            kinetic[round(float(row["t_s"]) / dt)] = float(row["kinetic_J"])
    m_p, m_b = float(p["charge.particle_mass_kg"]), float(p["charge.ball_mass_kg"])
    outputs = set(manifest["outputs"])
    for f in vtks + vtps + ["snapshots.pvd"]:
        if "snapshots/" + f not in outputs:
            fail("manifest outputs do not list snapshots/" + f)
    steps = []
    max_alpha = 0.0
    for f in vtks:
        step = int(f[len("snap_"):-4])
        steps.append(step)
        t = step * dt
        legacy = read_legacy(os.path.join(sdir, f))
        xml = read_xml(os.path.join(sdir, f[:-4] + ".vtp"))
        for poly, path in ((legacy, f), (xml, f[:-4] + ".vtp")):
            if poly.GetNumberOfPoints() != n + 1:
                fail("%s: %d points, expected %d particles + the ball" % (path, poly.GetNumberOfPoints(), n))
            if poly.GetNumberOfVerts() != n + 1:
                fail("%s: %d vertex cells, expected %d" % (path, poly.GetNumberOfVerts(), n + 1))
        a = arrays(legacy, f, True)
        b = arrays(xml, f[:-4] + ".vtp", True)
        pa, pb = vtk_to_numpy(legacy.GetPoints().GetData()), vtk_to_numpy(xml.GetPoints().GetData())
        if pa.shape != pb.shape or (pa != pb).any():
            fail("%s: the .vtk and .vtp points differ" % f)
        for name in a:
            if name in b and (a[name].shape != b[name].shape or (a[name] != b[name]).any()):
                fail("%s: point array '%s' differs between .vtk and .vtp" % (f, name))
        if len(errors):
            continue
        if list(a["id"]) != list(range(n + 1)):
            fail("%s: ids are not 0..%d" % (f, n))
        if list(a["kind"]) != [0] * n + [1]:
            fail("%s: kind is not 0 for the particles and 1 for the ball" % f)
        if any(abs(x - r_p) > 1e-9 * r_p for x in a["radius"][:n]) or abs(a["radius"][n] - r_b) > 1e-9 * r_b:
            fail("%s: radius is not %g m (particles) and %g m (ball)" % (f, r_p, r_b))
        for i in range(n):
            want = 0.0 if t <= t_ig[i] else 1.0 - math.exp(-k * (t - t_ig[i]) ** n_av)
            if abs(a["alpha"][i] - want) > 1e-6:
                fail("%s: particle %d alpha %.9g, Eq. (2) from ignition.csv gives %.9g" % (f, i, a["alpha"][i], want))
                break
        max_alpha = max(max_alpha, float(max(a["alpha"][:n])))
        # velocities against the energy balance's kinetic energy at the same step (energy.csv, vial frame)
        v2 = [float(sum(c * c for c in a["velocity"][i])) for i in range(n + 1)]
        ke = 0.5 * m_p * sum(v2[:n]) + 0.5 * m_b * v2[n]
        if step in kinetic and not abs(ke - kinetic[step]) <= 1e-5 * max(kinetic[step], 1e-12):
            fail("%s: kinetic energy from the snapshot's velocities %.9g J, energy.csv says %.9g J" % (f, ke, kinetic[step]))
        if step > 0 and step not in kinetic:
            fail("%s: energy.csv has no row at step %d to check the velocities against" % (f, step))
        for i in range(n + 1):  # no body wholly outside (the soft design contacts let a centre pass a wall a little)
            x, y, z = pa[i]
            r = r_b if i == n else r_p
            if abs(x) > 0.5 * L + r or math.hypot(y, z) > R + r:
                fail("%s: point %d at (%g, %g, %g) m is outside the vial" % (f, i, x, y, z))
                break
        th = [h for h in hist if abs(h - t) < 0.5 * dt]
        if not th:
            if any(abs(ta - t) < 0.5 * dt for ta in asked):  # the histograms are at the scene's times only
                fail("%s: x_histograms.csv has no histogram at t = %g s" % (f, t))
            else:
                print("%s: %d points, arrays %s (a snapshot of the series: no histogram at its time)" % (f, n + 1, sorted(a)))
            continue
        bins = hist[th[0]]
        for b, (lo, hi, count) in enumerate(bins):
            # the edge bins also hold the centres past the bases (sim/observers.cpp x_histogram clamps)
            c = sum(1 for i in range(n) if (lo <= pa[i][0] or b == 0) and (pa[i][0] < hi or b == len(bins) - 1))
            if c != count:
                fail("%s: %d particles with %g <= x < %g m, x_histograms.csv says %d" % (f, c, lo, hi, count))
                break
        print("%s: %d points, arrays %s, alpha max %.4f, histogram matches" % (f, n + 1, sorted(a), max(a["alpha"][:n])))
    if max_alpha <= 0 and not errors:
        fail("no particle has alpha > 0 in any snapshot: the alpha check checked nothing (the test scene must ignite)")
    # the ParaView time series
    pvd = os.path.join(sdir, "snapshots.pvd")
    root = ET.parse(pvd).getroot()
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        fail("%s: root is <%s type=%s>, expected <VTKFile type=Collection>" % (pvd, root.tag, root.get("type")))
    ds = root.findall("./Collection/DataSet")
    files = [d.get("file") for d in ds]
    times = [float(d.get("timestep")) for d in ds]
    if files != vtps:
        fail("%s lists %s, the folder has %s" % (pvd, files, vtps))
    for s, t, fn in zip(steps, times, files):
        if abs(t - s * dt) > 1e-12 * max(1.0, abs(t)):
            fail("%s: %s at timestep %r, expected step %d x dt = %r s" % (pvd, fn, t, s, s * dt))
    if times != sorted(times):
        fail("%s: times not in order: %s" % (pvd, times))
    print("snapshots.pvd: %d snapshots at t = %s s" % (len(times), ", ".join("%g" % t for t in times)))


def main():
    if len(sys.argv) >= 4 and sys.argv[3] == "--check-only":  # check an existing run folder
        check(sys.argv[4])
    else:
        binary, tmp = sys.argv[1], sys.argv[2]
        shutil.rmtree(tmp, ignore_errors=True)
        os.makedirs(tmp)
        scene = os.path.join(tmp, "vtk-small.toml")
        times = "[0.0, 0.05, 0.08, 0.1]"
        with open(scene, "w") as f:
            # design reading: this small scene ignites and spreads within its 0.1 s only there
            f.write('base = "run01"\n[charge]\nparticle_count = 1000\n[contacts]\nreading = "design"\n'
                    "[reaction]\nrelaxation_periods = 0.5\n"
                    "rate_constant_per_s = 2000\nalpha_min = 0.05\nmax_time_s = 0.1\n[output]\n"
                    "snapshot_times_s = %s\nhistogram_times_s = %s\nsnapshot_count = 5\n" % (times, times))
        out = os.path.join(tmp, "out")
        env = dict(os.environ, MILLVIZ_CACHE_DIR=os.path.join(tmp, "cache"))
        r = subprocess.run([binary, "run", scene, "--out", out, "--no-progress", "--no-cache"], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        print(r.stdout.strip())
        if r.returncode not in (0,):
            fail("millviz run exited %d" % r.returncode)
        else:
            check(out)
    if errors:
        print("%d failure(s)" % len(errors))
        sys.exit(1)
    print("OK")


if __name__ == "__main__":
    main()
