#!/bin/bash
# Stiff and extreme cases (CTest label `stiff`, docs/accuracy.md): each case either runs
# stably, with its error indicators reported, or is refused before running with a clear message.
# Prints a Markdown table of the outcomes. Usage: stiff_suite.sh <millviz binary> <scratch folder>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"
export MILLVIZ_CACHE_DIR="$tmp/cache"
fail=0
rows=""
# Every case states its contact reading: design (soft powder walls, where the pile sinks deepest; the
# reaction cases ignite within their short runs only there) unless the case sets reading=literal.
scene() {  # [reading=literal] scene <name> <particle count> <extra TOML> [snapshot times, e.g. "0.05"]
  printf 'base = "run01"\n[contacts]\nreading = "%s"\n[charge]\nparticle_count = %s\n[output]\nsnapshot_times_s = [%s]\nhistogram_times_s = []\n%b' "${reading:-design}" "$2" "${4:-}" "$3" > "$tmp/$1.toml"
}
indicators() {  # manifest -> short text of error indicators
  python3 - "$1" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
e = m["error_indicators"]
o = e["max_overlap_ratio"]
r = e.get("energy_balance_residual_rel")
print("max overlap/diameter: p-w %.2g, p-p %.2g, b-w %.2g; energy residual/dissipated %s; %d steps in %.1f s; peak memory %.0f MB" % (
    o["particle-wall"], o["particle-particle"], o["ball-wall"], "%.2g" % r if r is not None else "-", m["steps"], m["wall_time_s"], m["peak_memory_bytes"] / 2**20))
PY
}
# Outcome checks of a case that runs (tests/stiff_checks.py): set `bounds` before case_ to
# "<residual/D> <p-w> <p-p> <p-b> <b-w> [rules...]". The bounds lie above the values measured on this suite
# (docs/accuracy.md, the stiff cases; the measured value beside each case below), most of them 1.5 to 3
# times it, a few only 3-11 % above it, rounded up: the runs are bitwise reproducible, but an honest change to the
# engine (another summation order, another neighbour schedule) changes these chaotic trajectories and moves
# the indicators by tens of percent (docs/accuracy.md); a bound is never the measured value.
checks="$(dirname "$0")/stiff_checks.py"
bounds=""
# case <name> <expected exit status> <pattern expected in stdout+stderr, or -> <description> -- <millviz args...>
case_() {
  local name=$1 want=$2 pat=$3 what=$4; shift 5
  "$bin" "$@" --no-progress > "$tmp/$name.log" 2>&1
  local rc=$?
  local outcome
  if [ $rc -ne "$want" ]; then
    echo "FAIL: $name: exit status $rc, expected $want"; sed 's/^/    /' "$tmp/$name.log" | tail -5; fail=1; outcome="FAIL (exit $rc)"
  elif [ "$pat" != "-" ] && ! grep -q -E "$pat" "$tmp/$name.log"; then
    echo "FAIL: $name: output lacks /$pat/"; sed 's/^/    /' "$tmp/$name.log" | tail -5; fail=1; outcome="FAIL (message)"
  else
    echo "ok: $name (exit $rc)"
    if [ $rc -eq 4 ]; then outcome="stopped (exit 4): $(grep -m1 -E "$pat" "$tmp/$name.log" | cut -c1-200); outputs so far valid, checkpoint written"
    elif [ -f "$tmp/out_$name/manifest.json" ] && [ $rc -ne 3 ] && [ $rc -ne 2 ]; then
      outcome="runs (exit $rc): $(indicators "$tmp/out_$name/manifest.json")"
      if [ -z "$bounds" ]; then echo "FAIL: $name runs but states no outcome bounds"; fail=1; outcome="FAIL (no checks)"
      elif python3 "$checks" "$tmp/out_$name" $bounds > "$tmp/$name.checks" 2>&1; then sed 's/^/    /' "$tmp/$name.checks"
      else echo "FAIL: $name: outcome checks"; sed 's/^/    /' "$tmp/$name.checks"; fail=1; outcome="FAIL (checks)"; fi
    elif [ -n "$bounds" ]; then echo "FAIL: $name states outcome bounds but wrote no manifest to check them on"; fail=1; outcome="FAIL (no manifest)"
    else outcome="refused (exit $rc): $(grep -m1 -E "$pat" "$tmp/$name.log" | sed 's/|/\\|/g' | cut -c1-220)"; fi
  fi
  rows="$rows| $what | $outcome |\n"
  bounds=""
}
mech='[reaction]\nenabled = false\n'
# Powder at 14.6 Hz (design reading, measured p-w 0.98, p-p 0.59, p-b 1.17, b-w 0.011 over these cases): the
# pile pushes particles about one diameter into a base and the ball through particles (docs/accuracy.md: up to 1.2);
# b-w is the stiff wall set at ball speeds of ~4 m/s.
pile="1.5 1.0 1.8 0.02"
# Literal reading: stiff powder walls, so p-w stays tiny (measured 1.8e-4; the case's claim); residual 3.9e-5.
reading=literal scene literal 1000 "$mech" 0.05
bounds="1e-4 5e-4 1.0 1.8 0.02"
case_ literal 0 - "literal contact reading, exact wall flow, dt = 5 us" -- run "$tmp/literal.toml" --t-end 0.05 --out "$tmp/out_literal"
reading=literal scene literal_explicit 1000 "$mech[integration]\nwall_scheme = \"explicit\"\n"
case_ literal_explicit 3 "largest stable|stable dt|below" "literal reading, explicit walls, dt = 5 us" -- run "$tmp/literal_explicit.toml" --t-end 0.05 --out "$tmp/out_literal_explicit"
limit=$("$bin" check "$tmp/literal_explicit.toml" 2>/dev/null | awk '$1 == "particle-wall" {print $14}')
[ -n "$limit" ] || { echo "FAIL: no explicit stability limit from millviz check"; exit 1; }
below=$(python3 -c "print(0.9 * $limit)"); above=$(python3 -c "print(1.1 * $limit)")
start_on_base='[initial]\nblock_x_min_m = -0.0292\n'
reading=literal scene expl_090 1000 "$mech$start_on_base[integration]\nwall_scheme = \"explicit\"\ndt_s = $below\n" "$(python3 -c "print(5000 * $below)")"
# Starts at p-w 1.17 (centres 0.2 mm past the base); stable means it sinks no deeper than 1.3. In 0.11 ms
# nothing else touches (measured 0). Residual 7.6e-4: explicit damping near the limit is off (docs/accuracy.md).
bounds="2e-3 1.3 0.01 0.01 0.01"
case_ expl_090 0 - "explicit walls at 0.9 x their stability limit ($below s), particles starting pressed into a base" -- run "$tmp/expl_090.toml" --t-end $(python3 -c "print(5000 * $below)") --out "$tmp/out_expl_090"
reading=literal scene expl_110 1000 "$mech$start_on_base[integration]\nwall_scheme = \"explicit\"\ndt_s = $above\n"
case_ expl_110 3 "largest stable dt" "explicit walls at 1.1 x their stability limit ($above s)" -- run "$tmp/expl_110.toml" --t-end $(python3 -c "print(400 * $above)") --out "$tmp/out_expl_110"
scene nu40 1000 "$mech[kinematics]\nfrequency_hz = 40.0\n" 0.05
# 168 g: measured p-w 2.51, p-p 0.92, p-b 2.51, b-w 0.031, residual 7e-5 (docs/model.md "Walls": nothing escapes).
# The pile pushes centres up to 2 diameters past a base: beyond the hard containment limit (a radius), so
# the run must say so (a warning naming the overlap: the design contacts are too soft at 168 g).
bounds="2e-4 3.5 1.5 3.5 0.06"
case_ nu40 0 "warning: particle-wall overlap up to 2" "nu = 40 Hz (warns: contacts too soft)" -- run "$tmp/nu40.toml" --t-end 0.05 --out "$tmp/out_nu40"
fast='[reaction]\nrelaxation_periods = 0.5\n'
# Reaction cases at 14.6 Hz: residual 5.5e-5 .. 8.6e-5 measured; the pile bounds above.
scene k_big 1000 "$fast""rate_constant_per_s = 1.0e5\nalpha_min = 0.05\nignition_gap_m = 5.0e-3\n"
# the rule: every igniter-to-ignited delay inside [tau(0.05), tau(0.95)] = [0.15, 1.81] ms at its check
bounds="2e-4 $pile window stop=0.3 spreads=10"
case_ k_big 0 "complete|every particle ignited" "k = 1e5 1/s (window of 1.7 ms; alpha_min 0.05, d_ig 5e-3 m so that it spreads; ignition order checked)" -- run "$tmp/k_big.toml" --t-end 0.3 --out "$tmp/out_k_big"
python3 - "$tmp/out_k_big/ignition.csv" <<'PY' || { echo "FAIL: k = 1e5: ignition order"; fail=1; }
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
t = {int(r["particle_id"]): float(r["t_ig_s"]) for r in rows}
prev = -1
for r in rows:
    ti = float(r["t_ig_s"]); assert ti >= prev; prev = ti
    g = int(r["igniter_id"])
    if g >= 0: assert t[g] < ti, (r, t[g])
assert len(rows) > 10
PY
scene k_small 1000 "$fast""rate_constant_per_s = 1.0e-3\n"
# tau(0.3) = 35 s at k = 1e-3 1/s: no window opens within the horizon, so only the first particle ignites and
# there is no delay to check; the case checks that the run ends at its horizon (the window rule is k_big's,
# amin0's and amin049's)
bounds="2e-4 $pile stop=0.1"
case_ k_small 0 "horizon reached" "k = 1e-3 1/s (ends at its horizon with a note)" -- run "$tmp/k_small.toml" --t-end 0.1 --out "$tmp/out_k_small"
scene amin0 1000 "$fast""alpha_min = 0.0\n"
# alpha_min = 0: the window opens at ignition (delays from one step) and never closes: delays longer than
# tau(0.95) occur, and the mechanics stop only when every particle has ignited (or at the horizon)
bounds="2e-4 $pile window stop=0.15 no-close spreads=10"
case_ amin0 0 - "alpha_min = 0" -- run "$tmp/amin0.toml" --t-end 0.15 --out "$tmp/out_amin0"
scene amin049 1000 "$fast""alpha_min = 0.49\nignition_gap_m = 5.0e-3\n"
# alpha_min = 0.49: window [tau(0.49), tau(0.51)] = [15.0, 15.5] ms after ignition; every ignition inside
# it, and the mechanics stop at the first step after the last window closes. d_ig = 5e-3 m so that the
# reaction spreads and there are delays to check (at least 10 ignitions)
bounds="2e-4 $pile window stop=0.15 spreads=10"
case_ amin049 0 - "alpha_min = 0.49" -- run "$tmp/amin049.toml" --t-end 0.15 --out "$tmp/out_amin049"
scene amin05 1000 "$fast""alpha_min = 0.5\n"
case_ amin05 2 "empty ignition window.*alpha_min < 0.5" "alpha_min = 0.5" -- run "$tmp/amin05.toml" --out "$tmp/out_amin05"
# d_ig = 0 with alpha_min 0 (a window that never closes), so that it spreads (with 0.3 only the first particle ignites and there is
# nothing to check). ignition.csv from the replay has no gap column values (the replay does not know the
# gaps), so the case runs again with VTK snapshots at every ignition step, and each propagated ignition is
# checked there at a surface gap <= 0 (touching or overlapping).
scene dig0 1000 "$fast""ignition_gap_m = 0.0\nalpha_min = 0.0\n"
bounds="2e-4 $pile window stop=0.15 spreads=10"
case_ dig0 0 - "d_ig = 0 (touching or overlapping only; alpha_min 0, a window that never closes, so that it spreads; every ignition at overlap, from snapshots)" -- run "$tmp/dig0.toml" --t-end 0.15 --out "$tmp/out_dig0"
times=$(python3 -c "import csv; print(', '.join(sorted({r['t_ig_s'] for r in csv.DictReader(open('$tmp/out_dig0/ignition.csv'))}, key=float)))")
scene dig0_snap 1000 "$fast""ignition_gap_m = 0.0\nalpha_min = 0.0\n" "$times"
"$bin" run "$tmp/dig0_snap.toml" --t-end 0.15 --out "$tmp/out_dig0_snap" --no-progress > "$tmp/dig0_snap.log" 2>&1 \
  && cmp -s "$tmp/out_dig0/ignition.csv" "$tmp/out_dig0_snap/ignition.csv" \
  && python3 "$checks" "$tmp/out_dig0" 2e-4 $pile overlap-at="$tmp/out_dig0_snap" | sed 's/^/    /' && [ ${PIPESTATUS[0]} -eq 0 ] \
  || { echo "FAIL: d_ig = 0: an ignition not at overlap, or the snapshot run differs"; fail=1; rows="$rows| d_ig = 0 at overlap | FAIL |\n"; }
scene dig2 1000 "$fast""ignition_gap_m = 2.0e-3\n"
bounds="2e-4 $pile window stop=0.15 spreads=10"
case_ dig2 0 - "d_ig = 2e-3 m" -- run "$tmp/dig2.toml" --t-end 0.15 --out "$tmp/out_dig2"
scene one 1 ''
# one particle: no pair (p-p exactly 0); measured p-w 0.59, p-b 0.61, b-w 0.013, residual 6.7e-8
bounds="1e-6 1.0 0 1.0 0.02 stop=0.3"
case_ one 5 "never ignited" "one particle (no impact compresses it: exit 5, said so)" -- run "$tmp/one.toml" --t-end 0.3 --out "$tmp/out_one"
# 50,000 particles: the block moves rigidly with the vial until it meets a wall at ~6.5 ms, so 7 ms
# (1400 steps) is the shortest horizon with contacts (at 5 ms overlap and dissipation are 0). Measured p-w
# 0.080, p-p 0.080, nothing touches the ball yet (0), residual/D 3.1e-3: D is only 1.7e-4 J so soon after
# the first contacts (the residual itself is 5e-7 J), hence a bound of 1e-2.
scene big 50000 "$mech[initial]\nlattice_spacing_m = 4.0e-4\nblock_radius_m = 0.017\n" 0.007
bounds="1e-2 0.2 0.2 0.01 0.01"
case_ big 0 - "50,000 particles (1400 steps, until the first contacts)" -- run "$tmp/big.toml" --t-end 0.007 --out "$tmp/out_big"
# starts at p-w 1.17 and p-p 0.33; measured p-w 1.2, p-p 0.73, p-b 0.82, b-w 0.011, residual 2.2e-4
scene overlap 1000 "$mech[initial]\nlattice_spacing_m = 2.0e-4\nblock_x_min_m = -0.0292\n" 0.05
bounds="5e-4 1.3 1.0 1.8 0.02"
case_ overlap 0 - "particles starting overlapping each other (spacing 2e-4 m < 3e-4 m) and the base" -- run "$tmp/overlap.toml" --t-end 0.05 --out "$tmp/out_overlap"
scene nonfinite 1000 "$fast"
case_ nonfinite 4 "non-finite at step [0-9]+ .*particle [0-9]+ (x|vx)" "state turned non-finite mid-run (injected at 0.01 s)" -- run "$tmp/nonfinite.toml" --t-end 0.1 --out "$tmp/out_nonfinite" --no-cache --inject-nonfinite-at 0.01
python3 -c "import json,sys; json.load(open('$tmp/out_nonfinite/manifest.json'))" && head -1 "$tmp/out_nonfinite/impacts.csv" | grep -q t_start_s \
  && [ -s "$tmp/out_nonfinite/nonfinite-checkpoint.traj" ] || { echo "FAIL: non-finite: outputs or checkpoint missing"; fail=1; }
echo
echo "| case | outcome |"
echo "|---|---|"
printf "$rows"
exit $fail
