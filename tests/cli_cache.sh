#!/bin/sh
# millviz cache list / clean (docs/outputs.md "Trajectory cache, reaction replay and resumption"): a run's
# trajectory is listed with its scene, seed, reading and simulated time; clean --older-than keeps what was
# just used; clean --all keeps an entry whose lock another process holds and removes the idle ones, then
# that one once it is free; clean without a rule is bad input (exit 2).
# Usage: cli_cache.sh <millviz> <scratch folder>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"
export MILLVIZ_CACHE_DIR="$tmp/cache"
fail=0
printf 'base = "run01"\n[charge]\nparticle_count = 300\n[integration]\nseed = 7\n[reaction]\nenabled = false\n' > "$tmp/small.toml"
"$bin" run "$tmp/small.toml" --t-end 0.05 --out "$tmp/a" --no-progress > /dev/null 2>&1 || { echo "FAIL: the small run"; exit 1; }
"$bin" cache list > "$tmp/list1" 2>&1 || { cat "$tmp/list1"; echo "FAIL: cache list"; exit 1; }
grep -qE '\.traj +small +7 design +0\.05 ' "$tmp/list1" || { cat "$tmp/list1"; echo "FAIL: cache list does not show the run's scene, seed, reading and time"; fail=1; }
rc=0; "$bin" cache clean > /dev/null 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL: cache clean without --all or --older-than exited $rc, expected 2"; fail=1; }
"$bin" cache clean --older-than 1 > /dev/null 2>&1
[ "$(ls "$tmp/cache"/*.traj | wc -l)" -eq 1 ] || { echo "FAIL: clean --older-than 1 removed a trajectory used just now"; fail=1; }
# an entry whose lock another process holds (flock(1) on <entry>.lock, the lock millviz takes while it
# records or extends a trajectory) is kept by clean --all; the idle one is removed
printf 'base = "run01"\n[charge]\nparticle_count = 300\n[integration]\nseed = 8\n[reaction]\nenabled = false\n' > "$tmp/other.toml"
"$bin" run "$tmp/other.toml" --t-end 0.1 --out "$tmp/b" --no-progress > "$tmp/b.log" 2>&1 || { cat "$tmp/b.log"; echo "FAIL: the second run"; exit 1; }
busy=$(grep -l '"seed": 8' "$tmp/cache"/*.json | sed 's/\.json$//')
[ -f "$busy" ] || { echo "FAIL: no cache entry of the second run"; exit 1; }
# the holder says when it has the lock and keeps it until told to let go (no sleep-length guess)
rm -f "$tmp/held" "$tmp/release"
trap ': > "$tmp/release"' EXIT  # every exit lets the holder go
flock -w 60 "$busy.lock" sh -c ': > "$1"; i=0; while [ ! -e "$2" ] && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done' sh "$tmp/held" "$tmp/release" &
pid=$!
i=0; while [ ! -e "$tmp/held" ] && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done
[ -e "$tmp/held" ] || { echo "FAIL: flock did not take the entry's lock within 60 s"; exit 1; }
"$bin" cache clean --all > "$tmp/clean" 2>&1
: > "$tmp/release"
wait "$pid"
grep -q "kept .*another millviz process is using it" "$tmp/clean" || { cat "$tmp/clean"; echo "FAIL: clean --all did not keep the entry in use"; fail=1; }
grep -q "removed 1 trajectories" "$tmp/clean" || { cat "$tmp/clean"; echo "FAIL: clean --all did not remove the idle entry"; fail=1; }
"$bin" cache list | grep -qE '\.traj +other +8 ' || { echo "FAIL: the entry in use is not listed after the clean"; fail=1; }
"$bin" cache clean --all > /dev/null 2>&1
[ -z "$(ls "$tmp/cache" 2> /dev/null)" ] || { ls "$tmp/cache"; echo "FAIL: clean --all left files in the cache"; fail=1; }
[ $fail = 0 ] && echo "ok: cache list names each trajectory; clean keeps what is in use and removes the rest"
exit $fail
