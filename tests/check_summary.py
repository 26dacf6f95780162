#!/usr/bin/env python3
"""Recomputes an ensemble's ensemble_summary.csv from its ensemble_runs.csv, independently of millviz (the
type-7 empirical quantile written out here, as R's default), and checks every median and interval bound
(to 1e-12 relative), the seed counts, the fractions, and that q2.5 <= median <= q97.5 on every row.

Usage: check_summary.py <ensemble folder>"""
import csv
import math
import sys


def q7(v, p):  # Hyndman-Fan type 7: linear between order statistics
    v = sorted(v)
    h = (len(v) - 1) * p
    lo = math.floor(h)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def num(s):
    return float(s) if s != "" else math.nan


def main(d):
    runs = list(csv.DictReader(open(d + "/ensemble_runs.csv")))
    summary = list(csv.DictReader(open(d + "/ensemble_summary.csv")))
    cols = {"t_alpha_cum_0.1_s": "t_alpha_cum_0.1_s", "t_alpha_cum_0.5_s": "t_alpha_cum_0.5_s",
            "t_alpha_cum_0.9_s": "t_alpha_cum_0.9_s", "alpha_cum_final": "alpha_cum_final",
            "t_first_ignition_s": "t_first_ignition_s"}
    bad, checked = [], 0
    if not summary:
        bad.append("ensemble_summary.csv has no row")
    for s in summary:
        members = [r for r in runs if r["reading"] == s["reading"] and r["run"] == s["run"]]
        if int(s["seeds"]) != len(members) or not members:
            bad.append(f"{s['reading']} {s['run']}: seeds {s['seeds']}, {len(members)} rows in ensemble_runs.csv")
            continue
        for q, c in cols.items():
            v = [x for x in (num(r[c]) for r in members) if math.isfinite(x)]
            if int(s[q + "_seeds"]) != len(v):
                bad.append(f"{s['run']} {q}: {s[q + '_seeds']} seeds, {len(v)} finite values")
            want = {"median": q7(v, 0.5), "q2.5": q7(v, 0.025), "q97.5": q7(v, 0.975)} if v else {}
            for k, w in want.items():
                got = num(s[f"{q}_{k}"])
                checked += 1
                if not abs(got - w) <= 1e-12 * max(1.0, abs(w)):
                    bad.append(f"{s['reading']} {s['run']} {q}_{k}: {got}, recomputed {w}")
            if v and not num(s[q + "_q2.5"]) <= num(s[q + "_median"]) <= num(s[q + "_q97.5"]):
                bad.append(f"{s['run']} {q}: q2.5 <= median <= q97.5 does not hold")
        reach = sum(math.isfinite(num(r["t_alpha_cum_0.5_s"])) for r in members) / len(members)
        die = sum(int(r["ignited"]) < 10 for r in members) / len(members)
        for k, w in (("fraction_reaching_alpha_cum_0.5", reach), ("fraction_dying_out_below_10_ignitions", die)):
            checked += 1
            if abs(num(s[k]) - w) > 1e-12:
                bad.append(f"{s['run']} {k}: {s[k]}, recomputed {w}")
    for b in bad:
        print("FAIL: " + b)
    print(f"ensemble_summary.csv: {len(summary)} rows, {checked} values recomputed from ensemble_runs.csv" + ("" if not bad else f", {len(bad)} wrong"))
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
