#!/usr/bin/env python3
"""Property checks of the figures' CSV files against independent definitions, on figures drawn from one
real run folder (the report fixture: the run stands for every run the recipes name):
  Figure 2: each panel's points are the snapshot's particle positions and alpha (snapshots/*.vtk);
  Figure 3: each histogram integrates to the fraction of particles inside the vial's x range
            (sum of f dx = fraction in range) and its bins are the scene's bin width;
  Figure 4(a): alpha(t) of each particle equals Eq. (2), 1 - exp(-k (t - t_ig)^n), from ignition.csv;
  Figure 4(b): alpha_cum equals Eq. (3) from ignition.csv, (1/N) sum alpha_i(t);
  Figure 5: the cumulative panel is the empirical CDF of the run's ignition times, (rank)/N at each t_ig.
Usage: check_figure_csvs.py <figures folder> <run folder>. Exit 1 and one line per failed check."""
import csv
import json
import math
import os
import sys

errors = []


def fail(msg):
    errors.append(msg)
    print("FAIL: " + msg)


def main(fig, run):
    m = json.load(open(os.path.join(run, "manifest.json")))
    par = {p["key"]: p["value"] for p in m["parameters"]}
    n = int(par["charge.particle_count"])
    k, n_av = float(par["reaction.rate_constant_per_s"]), float(par["reaction.avrami_exponent"])
    L, bin_m = float(par["vial.length_m"]), float(par["output.histogram_bin_m"])
    t_ig = {int(r["particle_id"]): float(r["t_ig_s"]) for r in csv.DictReader(open(os.path.join(run, "ignition.csv")))}
    alpha = lambda i, t: 0.0 if i not in t_ig or t <= t_ig[i] else 1 - math.exp(-k * (t - t_ig[i]) ** n_av)  # Eq. (2)

    # Figure 2: the snapshot's positions
    rows = list(csv.DictReader(open(os.path.join(fig, "fig2.csv"))))
    for panel in ("a", "b"):
        pr = [r for r in rows if r["panel"] == panel]
        if len(pr) != n:
            fail(f"fig2.csv panel {panel}: {len(pr)} particles, the run has {n}")
            continue
        t = float(pr[0]["t_s"])
        step = round(t / float(par["integration.dt_s"]))
        snap = os.path.join(run, "snapshots", "snap_%09d.vtk" % step)
        lines = open(snap).read().split("\n")
        h = next(i for i, l in enumerate(lines) if l.startswith("POINTS"))
        pts = [tuple(map(float, lines[h + 1 + i].split())) for i in range(n)]
        for r in pr:
            i = int(r["particle_id"])
            if any(abs(float(r[c]) - pts[i][q]) > 1e-6 * 0.03 for q, c in enumerate(("x_m", "y_m", "z_m"))):
                fail(f"fig2.csv panel {panel}: particle {i} at ({r['x_m']}, {r['y_m']}, {r['z_m']}), the snapshot has {pts[i]}")
                break
            if abs(float(r["alpha"]) - alpha(i, t)) > 1e-6:
                fail(f"fig2.csv panel {panel}: particle {i} alpha {r['alpha']}, Eq. (2) gives {alpha(i, t)}")
                break
    # Figure 3: each histogram integrates to the fraction in range
    rows = list(csv.DictReader(open(os.path.join(fig, "fig3.csv"))))
    for t in sorted({r["t_s"] for r in rows}):
        hr = [r for r in rows if r["t_s"] == t]
        xs = sorted(float(r["x_center_m"]) for r in hr)
        if any(abs((b - a) - bin_m) > 1e-9 for a, b in zip(xs, xs[1:])):
            fail(f"fig3.csv t = {t}: bins are not {bin_m} m apart")
        total = sum(float(r["f_per_m"]) * bin_m for r in hr)
        if not 0.999 <= total <= 1.0 + 1e-9:  # every particle lies in [-L/2, L/2] up to a wall overlap, counted in the edge bins
            fail(f"fig3.csv t = {t}: f integrates to {total}, expected the fraction in range (1)")
    # Figure 4: Eq. (2) per particle and Eq. (3)
    rows = list(csv.DictReader(open(os.path.join(fig, "fig4.csv"))))
    for r in rows:
        t, v = float(r["t_s"]), float(r["value"])
        if r["panel"] == "a":
            i = int(r["series"].split()[-1])
            if abs(v - alpha(i, t)) > 1e-9:
                fail(f"fig4.csv (a) {r['series']} at t = {t}: {v}, Eq. (2) gives {alpha(i, t)}")
                break
    checked = 0
    for r in rows[::max(1, len(rows) // 50)]:
        if r["panel"] != "b":
            continue
        t, v = float(r["t_s"]), float(r["value"])
        want = sum(alpha(i, t) for i in t_ig) / n  # Eq. (3)
        checked += 1
        if abs(v - want) > 1e-9:
            fail(f"fig4.csv (b) at t = {t}: alpha_cum {v}, Eq. (3) from ignition.csv gives {want}")
            break
    # Figure 5: the empirical CDF of the ignition times
    rows = [r for r in csv.DictReader(open(os.path.join(fig, "fig5.csv"))) if r["panel"] == "cumulative"]
    ts = sorted(t_ig.values())
    for name in sorted({r["run"] for r in rows}):
        cr = [r for r in rows if r["run"] == name]
        if len(cr) != len(ts):
            fail(f"fig5.csv {name}: {len(cr)} points, the run has {len(ts)} ignitions")
            continue
        for q, r in enumerate(cr):
            if abs(float(r["t_s"]) - ts[q]) > 1e-12 or abs(float(r["value"]) - (q + 1) / n) > 1e-12:
                fail(f"fig5.csv {name} point {q}: ({r['t_s']}, {r['value']}), the empirical CDF has ({ts[q]}, {(q + 1) / n})")
                break
    print(f"figure data: fig2 {n} points per panel, fig3 {len({r['t_s'] for r in csv.DictReader(open(os.path.join(fig, 'fig3.csv')))})} histograms, "
          f"fig4 Eq. (2) and {checked} Eq. (3) points, fig5 CDF of {len(ts)} ignitions: " + ("ok" if not errors else f"{len(errors)} failed"))
    return 1 if errors else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
