#!/bin/sh
# Four millviz processes on one cache at once, two per key (docs/outputs.md "Trajectory cache, reaction replay and resumption"): each key is
# simulated once (the second process waits on the entry's lock and replays on what the first saved), no
# process reads a torn file, and the two runs of a key give the same outputs. Usage: cli_shared_cache.sh <millviz> <scratch>
# The design reading with d_ig = 3e-3 m and alpha_min = 0.05: with 1000 particles the reaction spreads (at
# least 20 ignitions per key, checked) within its 0.2 s, so the compared outputs hold a propagation.
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"
export MILLVIZ_CACHE_DIR="$tmp/cache"
fail=0
for s in 1 2; do
  printf 'base = "run01"\n[charge]\nparticle_count = 1000\n[contacts]\nreading = "design"\n[integration]\nseed = %s\n[reaction]\nmax_time_s = 0.2\nignition_gap_m = 3.0e-3\nalpha_min = 0.05\n[output]\nsnapshot_times_s = []\nhistogram_times_s = []\n' "$s" > "$tmp/key$s.toml"
done
pids=""
for s in 1 2; do
  for copy in a b; do
    "$bin" run "$tmp/key$s.toml" --out "$tmp/out-$s-$copy" --no-progress > "$tmp/log-$s-$copy" 2>&1 &
    pids="$pids $!"
  done
done
for p in $pids; do wait "$p" || { echo "FAIL: a process exited with $?"; fail=1; }; done
for s in 1 2; do
  n=$(grep -l '"source": "simulated by this run"' "$tmp/out-$s-a/manifest.json" "$tmp/out-$s-b/manifest.json" | wc -l)
  [ "$n" -eq 1 ] || { echo "FAIL: key $s was simulated by $n processes, expected 1"; fail=1; }
  ig=$(($(wc -l < "$tmp/out-$s-a/ignition.csv") - 1))
  [ "$ig" -ge 20 ] || { echo "FAIL: key $s: $ig ignitions, the test needs a spreading reaction (>= 20)"; fail=1; }
  for f in alpha_cum.csv ignition.csv impacts.csv; do
    cmp -s "$tmp/out-$s-a/$f" "$tmp/out-$s-b/$f" || { echo "FAIL: key $s: $f differs between the two processes"; fail=1; }
  done
done
grep -q "waiting for another millviz process" "$tmp"/log-* || { echo "FAIL: no process waited for another; the test did not race"; fail=1; }
k=$(find "$tmp/cache" -name '*.traj' | wc -l)
[ "$k" -eq 2 ] || { echo "FAIL: $k cache entries, expected 2"; fail=1; }
l=$(find "$tmp/cache" -name '*.lock' | wc -l)
[ "$l" -eq 0 ] || { echo "FAIL: $l lock files left in the cache, expected none (each holder removes its own)"; fail=1; }
[ $fail = 0 ] && echo "ok: 4 processes, 2 keys: each simulated once, the waiting ones reused it, outputs equal"
exit $fail
