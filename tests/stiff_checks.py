#!/usr/bin/env python3
"""Outcome checks of the stiff suite (tests/stiff_suite.sh): bounds on a run's error indicators, bodies
inside the vial, and the reaction rule each case is about, read from its manifest.json and CSVs.

  stiff_checks.py <out dir> <residual/D bound> <p-w> <p-p> <p-b> <b-w> [rule ...]

The indicator bounds are per case (the suite states why beside each); rules:
  window          every igniter-to-ignited delay inside [tau(alpha_min), tau(1 - alpha_min)] at its step
  stop=T_END      the mechanics stop where the replay's rule says (last ignition, first step after the last
                  window closes, or the horizon T_END [s] when that is later or a window never closes)
  no-close        alpha_min = 0: delays longer than the window of alpha_min = 0.05 occur (it never closes)
  spreads=N       at least N particles ignited
  overlap-at=DIR  every propagated ignition at a surface gap <= 0, from DIR's snapshots at the ignition steps
Exit status 1 and a line per failed check; one line of measured values otherwise.
"""
import csv
import glob
import json
import math
import os
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


out, res_bound, *rest = sys.argv[1:]
bounds = dict(zip(["particle-wall", "particle-particle", "particle-ball", "ball-wall"], map(float, rest[:4])))
rules = rest[4:]
m = json.load(open(os.path.join(out, "manifest.json")))
par = {p["key"]: p["value"] for p in m["parameters"]}
num = lambda k: float(par[k])
dt = num("integration.dt_s")
H, R = num("vial.length_m") / 2, num("vial.radius_m")
d, D = num("charge.particle_diameter_m"), num("charge.ball_diameter_m")
e = m["error_indicators"]
errors = []

# Energy balance: the dissipation must be > 0 (contacts happened) and the residual under the case's bound.
D_j = e["energy_dissipated_J"]
rel = e.get("energy_balance_residual_rel")
if not D_j > 0:
    errors.append("no energy dissipated (no contact happened)")
if rel is None or not rel <= float(res_bound):
    errors.append("energy residual/dissipated %s > %s" % (rel, res_bound))
# Largest overlap per class over every step (the engine records it in each force pass).
o = e["max_overlap_ratio"]
for c, b in bounds.items():
    if not o[c] <= b:
        errors.append("max overlap/diameter %s %.3g > %.3g" % (c, o[c], b))

# Containment. The wall overlap is a signed distance evaluated at every step, also for a body past the wall,
# so the p-w and b-w bounds above already keep every centre within (bound - 1/2) diameters of the walls over
# the whole run. The last VTK snapshot, when the case writes one, checks the positions themselves against
# the same limits: |x| <= L/2 - r + bound d, sqrt(y^2 + z^2) <= R - r + bound d (ball: its radius and D).
snaps = sorted(glob.glob(os.path.join(out, "snapshots", "snap_*.vtk")))
checked_snapshot = ""
if snaps and "overlap-at" not in " ".join(rules):
    pts = []
    with open(snaps[-1]) as f:
        lines = f.read().split("\n")
    k = next(i for i, l in enumerate(lines) if l.startswith("POINTS"))
    n_pts = int(lines[k].split()[1])
    pts = [tuple(map(float, lines[k + 1 + i].split())) for i in range(n_pts)]
    for i, (x, y, z) in enumerate(pts):
        ball = i == n_pts - 1
        rad, dia, b = (D / 2, D, bounds["ball-wall"]) if ball else (d / 2, d, bounds["particle-wall"])
        if abs(x) > H - rad + b * dia or math.hypot(y, z) > R - rad + b * dia:
            errors.append("%s %d outside the vial at (%g, %g, %g) in %s" % ("ball" if ball else "particle", i, x, y, z, snaps[-1]))
            break
        # a hard limit whatever the case's overlap bound: no centre more than one radius past a wall, unless
        # the run says so itself (manifest "warnings": the contacts were too soft for the case)
        soft = any("overlap up to" in w for w in m.get("warnings", []))
        if (abs(x) > H + rad or math.hypot(y, z) > R + rad) and not soft:
            errors.append("%s %d: centre more than a radius past a wall at (%g, %g, %g) in %s" % ("ball" if ball else "particle", i, x, y, z, snaps[-1]))
            break
    checked_snapshot = "; %d bodies inside the vial at %s" % (n_pts, os.path.basename(snaps[-1]))

# Reaction rules.
info = ""
if rules:
    k_rate, n_av = num("reaction.rate_constant_per_s"), num("reaction.avrami_exponent")
    a_min = num("reaction.alpha_min")
    ci = int(num("reaction.check_interval_steps"))
    tau = lambda a: (-math.log(1 - a) / k_rate) ** (1 / n_av) if a < 1 else math.inf  # Eq. (2) inverted
    tau_open, tau_close = tau(a_min), tau(1 - a_min)
    rows = list(csv.DictReader(open(os.path.join(out, "ignition.csv"))))
    step = {int(r["particle_id"]): round(float(r["t_ig_s"]) / dt) for r in rows}
    for r in rows:
        if abs(step[int(r["particle_id"])] * dt - float(r["t_ig_s"])) > 1e-9 * dt:
            errors.append("ignition time %s is not a step" % r["t_ig_s"])
    pairs = [(int(r["particle_id"]), int(r["igniter_id"])) for r in rows if int(r["igniter_id"]) >= 0]
    delays = [step[j] * dt - step[g] * dt for j, g in pairs]  # as the engine: t - t_ig, both step * dt
    n_part = int(num("charge.particle_count"))
    t_end = m["simulated_time_s"]
    info = "; %d ignited, window [%.4g, %.4g] s" % (len(rows), tau_open, tau_close)
    if delays:
        info += ", delays %.4g .. %.4g s" % (min(delays), max(delays))
    for rule in rules:
        if rule == "window":
            for (j, g), dl in zip(pairs, delays):
                if not (tau_open <= dl <= tau_close) or step[j] % ci:
                    errors.append("particle %d ignited by %d after %.6g s, outside the window [%.6g, %.6g] s" % (j, g, dl, tau_open, tau_close))
                    break
                if step[j] <= step[g]:
                    errors.append("particle %d ignited at the check its igniter %d ignited" % (j, g))
                    break
        elif rule.startswith("stop="):
            horizon = float(rule[5:])
            stopped = m["reaction"]["mechanics_stopped_at_s"]
            t_last = max(step.values()) * dt if step else None
            if t_last is None:
                want = None  # never ignited: the mechanics go on to the horizon
            elif len(rows) == n_part:
                want = t_last  # every particle ignited: nothing more needs the mechanics
            elif math.isinf(tau_close):
                want = None  # alpha_min = 0: a window never closes, the mechanics go on to the horizon
            else:
                L = t_last + tau_close
                s = math.floor(L / dt) - 1
                while not s * dt > L:
                    s += 1
                want = s * dt if s * dt <= horizon else None  # first step after the last window closes
            info += ", mechanics stopped at %s s (rule: %s)" % (stopped, want)
            if want is None:
                if stopped is not None or abs(t_end - horizon) > 1e-3 * dt:
                    errors.append("mechanics stopped at %s s (%.9g s simulated); the rule says they run to the horizon %g s" % (stopped, t_end, horizon))
            elif stopped is None or abs(stopped - want) > 1e-3 * dt:
                errors.append("mechanics stopped at %s s, the rule says %.9g s" % (stopped, want))
        elif rule == "no-close":
            if not max(delays, default=0) > tau(0.95):
                errors.append("no delay beyond %.4g s: the window looks closed" % tau(0.95))
        elif rule.startswith("spreads="):
            if len(rows) < int(rule[8:]):
                errors.append("only %d ignited, need %s to test propagation" % (len(rows), rule[8:]))
        elif rule.startswith("overlap-at="):
            sdir = rule[11:]
            worst = -math.inf
            for j, g in pairs:
                path = os.path.join(sdir, "snapshots", "snap_%09d.vtk" % step[j])
                if not os.path.exists(path):
                    errors.append("no snapshot at step %d" % step[j])
                    break
                with open(path) as f:
                    lines = f.read().split("\n")
                k = next(i for i, l in enumerate(lines) if l.startswith("POINTS"))
                pj = list(map(float, lines[k + 1 + j].split()))
                pg = list(map(float, lines[k + 1 + g].split()))
                gap = math.dist(pj, pg) - d  # surface gap [m]
                worst = max(worst, gap)
            # positions have 9 significant digits (~1e-11 m at 1 cm): a touching pair may read 1e-10 m apart
            if worst > 1e-10:
                errors.append("an ignition at surface gap %.3g m > 0 = d_ig" % worst)
            info += ", largest surface gap at ignition %.3g m over %d propagated ignitions" % (worst, len(pairs))

print("measured: residual/D %s (bound %s), dissipated %.3g J; max overlap/diameter %s%s%s" % (
    "%.3g" % rel if rel is not None else "-", res_bound, D_j,
    ", ".join("%s %.3g (bound %g)" % (c, o[c], b) for c, b in bounds.items()), checked_snapshot, info))
for x in errors:
    print("FAIL: " + x)
sys.exit(1 if errors else 0)
