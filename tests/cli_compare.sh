#!/bin/sh
# millviz compare on hand-built ensemble folders (runs/compare.h): the same folder against itself (exit 0,
# p = 1 everywhere); t(alpha_cum = 0.5) of run01 shifted by 0.1 s in every seed of B (exit 1, that quantity
# and the claim samples shifted with it differ after Holm, the others not); seeds 1-4 against 5-8 of one
# population (exit 0); a missing folder (exit 2, named). Usage: cli_compare.sh <millviz> <scratch folder>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp/A" "$tmp/B" "$tmp/lo" "$tmp/hi"
fail=0
header="reading,seed,run,nu_hz,k_per_s,d_ig_m,alpha_min,t_alpha_cum_0.1_s,t_alpha_cum_0.5_s,t_alpha_cum_0.9_s,alpha_cum_final,ignited,t_first_ignition_s,first_ignition_candidates,simulated_time_s,end_reason"
row() {  # row <seed> <run> <t05>
  echo "design,$1,$2,14.6,684.5,7e-04,0.3,0.19,$3,0.23,0.99$1,4990,0.139,3,0.3,\"reaction extinguished, 10 particles never ignited\""
}
claims() {  # claims <file> <first sample> : one claim whose samples are 8 values from the first
  python3 - "$1" "$2" <<'PY'
import json, sys
s = float(sys.argv[2])
json.dump([{"id": "restitution", "claim": "c", "quote": "q", "where": "w", "rule": "r", "reading": "design", "note": "",
            "values": [{"definition": "v_out / v_in", "primary": True, "value": s, "lo": s, "hi": s, "n": 8, "text": "t",
                        "verdict": "differs", "samples": [s + 0.001 * k for k in range(8)]}]}], open(sys.argv[1], "w"))
PY
}
{ echo "$header"; for s in 1 2 3 4 5 6 7 8; do row $s run01 "0.20$s"; row $s run02 "0.15$s"; done; } > "$tmp/A/ensemble_runs.csv"
{ echo "$header"; for s in 1 2 3 4 5 6 7 8; do row $s run01 "0.30$s"; row $s run02 "0.15$s"; done; } > "$tmp/B/ensemble_runs.csv"
claims "$tmp/A/claims.json" 0.61; claims "$tmp/B/claims.json" 0.71
{ echo "$header"; for s in 1 3 5 7; do row $s run01 "0.20$s"; done; } > "$tmp/lo/ensemble_runs.csv"
{ echo "$header"; for s in 2 4 6 8; do row $s run01 "0.20$s"; done; } > "$tmp/hi/ensemble_runs.csv"

"$bin" compare "$tmp/A" "$tmp/A" > "$tmp/same.log" 2>&1; rc=$?
[ $rc -eq 0 ] || { echo "FAIL: A against A: exit $rc"; fail=1; }
grep -q "13 quantities compared.*smallest p 1; 0 differ" "$tmp/same.log" || { echo "FAIL: A against A"; cat "$tmp/same.log"; fail=1; }

"$bin" compare "$tmp/A" "$tmp/B" --out "$tmp/AB" > "$tmp/shift.log" 2>&1; rc=$?
[ $rc -eq 1 ] || { echo "FAIL: A against B: exit $rc, expected 1"; fail=1; }
grep -q "| design | run01 | t_alpha_cum_0.5_s | 0.2045 | 0.3045 | 0.1 | 8, 8 | 0.000155 (exact) | \*\*differs\*\* |" "$tmp/shift.log" \
  || { echo "FAIL: the shifted t05 is not found to differ"; cat "$tmp/shift.log"; fail=1; }
grep -q "| design | restitution | v_out / v_in | .* | \*\*differs\*\* |" "$tmp/shift.log" || { echo "FAIL: the shifted claim samples"; fail=1; }
grep -q "| design | run02 | t_alpha_cum_0.5_s | .* | same |" "$tmp/shift.log" || { echo "FAIL: an unshifted quantity differs"; fail=1; }
grep -q "2 differ beyond the seeds' spread" "$tmp/shift.log" || { echo "FAIL: A against B count"; cat "$tmp/shift.log"; fail=1; }
[ -f "$tmp/AB/compare.md" ] && [ -f "$tmp/AB/compare.csv" ] || { echo "FAIL: --out files"; fail=1; }

"$bin" compare "$tmp/lo" "$tmp/hi" > "$tmp/halves.log" 2>&1; rc=$?
[ $rc -eq 0 ] || { echo "FAIL: seeds 1,3,5,7 against 2,4,6,8 of one population: exit $rc"; cat "$tmp/halves.log"; fail=1; }

"$bin" compare "$tmp/A" "$tmp/none" > "$tmp/missing.log" 2>&1; rc=$?
[ $rc -eq 2 ] && grep -q "none: no such folder" "$tmp/missing.log" || { echo "FAIL: missing folder: exit $rc"; cat "$tmp/missing.log"; fail=1; }
[ $fail -eq 0 ] && echo "cli_compare: ok"
exit $fail
