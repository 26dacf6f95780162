#!/bin/sh
# Kill and resume: a run killed in the middle (after a checkpoint) and started again with the same command
# writes outputs bitwise identical to an uninterrupted run; a run after it reuses the cached trajectory
# without simulating; a corrupt cache file is named and replaced.
# Usage: cli_resume.sh <millviz binary> <scratch folder>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"
# design reading: this 1000-particle scene ignites before its short 0.06 s horizon only there
printf 'base = "run01"\n[charge]\nparticle_count = 1000\n[contacts]\nreading = "design"\n[reaction]\nrelaxation_periods = 0.5\nmax_time_s = 0.5\n[output]\nsnapshot_times_s = [0.1]\nhistogram_times_s = [0.05]\n' > "$tmp/resume.toml"
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" run "$tmp/resume.toml" --out "$tmp/a" --no-progress > /dev/null || { echo "FAIL: uninterrupted run"; exit 1; }
# interrupted: checkpoint after every 0.02 s of simulated time, kill -9 once the first checkpoint is there
MILLVIZ_CACHE_DIR="$tmp/cache-b" "$bin" run "$tmp/resume.toml" --out "$tmp/b" --no-progress --checkpoint-every 0 > /dev/null 2>&1 &
pid=$!
i=0
while [ -z "$(ls "$tmp/cache-b"/*.traj 2>/dev/null)" ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
[ -e "$tmp/b/manifest.json" ] && { echo "FAIL: the run finished before it could be killed; the test proves nothing"; exit 1; }
[ -n "$(ls "$tmp/cache-b"/*.traj 2>/dev/null)" ] || { echo "FAIL: no checkpoint written"; exit 1; }
MILLVIZ_CACHE_DIR="$tmp/cache-b" "$bin" run "$tmp/resume.toml" --out "$tmp/b" --no-progress > /dev/null || { echo "FAIL: resumed run"; exit 1; }
grep -q '"source": "cache, extended by this run"' "$tmp/b/manifest.json" || { echo "FAIL: the second run did not resume from the checkpoint"; grep '"source"' "$tmp/b/manifest.json"; exit 1; }
fail=0
# every file of the run folder, the manifest without its timing and provenance fields
python3 "$(dirname "$0")/compare_runs.py" "$tmp/a" "$tmp/b" || { echo "FAIL: the resumed run's folder differs from the uninterrupted one's"; fail=1; }
# a second command on the same trajectory replays without simulating
printf 'base = "resume.toml"\n[reaction]\nrate_constant_per_s = 2000\n' > "$tmp/faster.toml"
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" run "$tmp/faster.toml" --out "$tmp/c" --no-progress > /dev/null || { echo "FAIL: run on the cached trajectory"; exit 1; }
grep -q '"steps_simulated_by_this_run": 0' "$tmp/c/manifest.json" || { echo "FAIL: a faster reaction on a cached trajectory re-simulated"; fail=1; }
# a shorter horizon on a longer cached trajectory gives what a trajectory of its own length gives
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" run "$tmp/resume.toml" --t-end 0.06 --out "$tmp/short-cached" --no-progress > /dev/null
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" run "$tmp/resume.toml" --t-end 0.06 --out "$tmp/short-fresh" --no-progress --no-cache > /dev/null
for f in ignition.csv alpha_cum.csv impacts.csv energy.csv; do
  cmp -s "$tmp/short-cached/$f" "$tmp/short-fresh/$f" || { echo "FAIL: $f of a short run differs between a long cached trajectory and its own"; fail=1; }
done
# a corrupt cache file is reported and replaced
f=$(ls "$tmp/cache-a"/*.traj | head -1)
printf 'garbage' | dd of="$f" bs=1 seek=200 conv=notrunc 2>/dev/null
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" run "$tmp/faster.toml" --out "$tmp/d" --no-progress > /dev/null 2> "$tmp/err" || { echo "FAIL: run after corruption"; exit 1; }
grep -q "corrupt" "$tmp/err" && grep -q "$f" "$tmp/err" || { echo "FAIL: the corrupt cache file was not named"; cat "$tmp/err"; fail=1; }
cmp -s "$tmp/c/ignition.csv" "$tmp/d/ignition.csv" || { echo "FAIL: re-simulation after corruption differs"; fail=1; }
[ $fail = 0 ] && echo "killed and resumed run bitwise identical to the uninterrupted one; cache reused; corruption named"
exit $fail
