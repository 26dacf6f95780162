#!/bin/sh
# Same scene, same seed, same binary: every output file is bitwise identical for --threads 1 and 2
# (the manifest differs only in wall time, rate and thread count, which are left out of the comparison).
# The design reading, in which this small scene ignites early and spreads within its 0.08 s (the literal,
# default reading's first ignition here is at 0.082 s); the engine's determinism in the default reading is
# Determinism.OneAndTwoThreadsAreBitwiseIdentical.
# Usage: cli_determinism.sh <millviz binary> <scratch folder>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"
printf 'base = "run01"\n[charge]\nparticle_count = 2000\n[contacts]\nreading = "design"\n[reaction]\nrelaxation_periods = 0.5\n[output]\nsnapshot_times_s = [0.02, 0.05]\nhistogram_times_s = [0.03, 0.05]\n[render]\nwidth_px = 320\nheight_px = 180\n[video]\nframe_interval_s = 0.005\n' > "$tmp/small.toml"
for t in 1 2; do
  "$bin" run "$tmp/small.toml" --t-end 0.08 --threads $t --out "$tmp/t$t" --no-progress --no-cache --video --at 0.06 > /dev/null || { echo "FAIL: run with $t threads"; exit 1; }
done
fail=0
n=$(($(wc -l < "$tmp/t1/ignition.csv") - 1))
[ "$n" -ge 20 ] || { echo "FAIL: only $n particles ignited: the test checks too little of the reaction"; fail=1; }
for f in impacts.csv energy.csv x_histograms.csv alpha_cum.csv ignition.csv snapshots/snap_000004000.vtk snapshots/snap_000010000.vtk snapshots/snap_000004000.vtp snapshots/snap_000010000.vtp snapshots/snapshots.pvd small.mp4 still_t0.06.png; do
  cmp -s "$tmp/t1/$f" "$tmp/t2/$f" || { echo "FAIL: $f differs between 1 and 2 threads"; fail=1; }
done
strip() { grep -v -E '"(wall_time_s|dem_wall_time_s|replay_ms|peak_memory_bytes|particle_steps_per_s|threads|threads_before_log|render_ms_per_frame|encode_ms_per_frame|png_ms_per_frame)"' "$1"; }
strip "$tmp/t1/manifest.json" > "$tmp/m1"; strip "$tmp/t2/manifest.json" > "$tmp/m2"
cmp -s "$tmp/m1" "$tmp/m2" || { echo "FAIL: manifests differ beyond timing"; diff "$tmp/m1" "$tmp/m2" | head; fail=1; }
[ $fail = 0 ] && echo "outputs bitwise identical for 1 and 2 threads"
exit $fail
