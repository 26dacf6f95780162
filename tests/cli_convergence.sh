#!/bin/sh
# millviz convergence on a short horizon (docs: "Accuracy and stability"): a 300-particle run 1 branched
# after relaxation to three time steps and both wall schemes. Every row must run (the state recorded at
# the scene's dt is loaded at each other dt: the regression "checkpoint state: ball contact step out of
# range"), and the explicit scheme's ball-position error must be smaller at the finest dt than at the
# coarsest, with an observed order (least-squares slope over the three) above 0.5.
# Usage: cli_convergence.sh <millviz> <scratch folder>
set -eu
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp"
printf 'base = "run01"\n[charge]\nparticle_count = 300\n[integration]\nseed = 1\n' > small.toml  # seed stated, not the default's
rc=0
"$bin" convergence small.toml --dt 2e-5 1e-5 5e-6 --t-end 0.004 --t-short 0.002 --out conv > log.txt 2>&1 || rc=$?
[ "$rc" -eq 0 ] || { cat log.txt; echo "FAIL: convergence exited $rc"; exit 1; }
for f in convergence.csv orders.csv work_precision.png work_precision.svg work_precision.pdf; do
  [ -s "conv/$f" ] || { echo "FAIL: conv/$f missing or empty"; exit 1; }
done
python3 - conv <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/convergence.csv")))
want = {(s, d) for s in ("explicit", "exact") for d in ("2e-05", "1e-05", "5e-06")}
got = {(r["scheme"], r["dt_s"]) for r in rows}
assert got == want, f"rows {sorted(got)}, expected {sorted(want)}"
for r in rows:
    assert r["status"] == "ok", f"{r['scheme']} dt {r['dt_s']}: {r['status']}"
    e = float(r["ball_position_error_m"])
    assert math.isfinite(e) and e >= 0, f"{r['scheme']} dt {r['dt_s']}: ball error {e}"
ex = sorted((float(r["dt_s"]), float(r["ball_position_error_m"])) for r in rows if r["scheme"] == "explicit")
assert ex[0][1] < ex[2][1], f"explicit ball error at the finest dt is not below the coarsest's: {ex}"
orders = {(r["scheme"], r["measure"]): r["observed_order"] for r in csv.DictReader(open(sys.argv[1] + "/orders.csv"))}
o = float(orders[("explicit", "ball")])
assert o > 0.5, f"explicit ball order {o}"
print(f"convergence: 6 rows ok; explicit ball error {ex[2][1]:.3g} .. {ex[0][1]:.3g} m, order {o:.2f}")
PY
