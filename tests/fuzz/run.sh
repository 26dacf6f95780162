#!/bin/sh
# Builds the libFuzzer harnesses with clang, ASan and UBSan in their own build folder and runs each for
# <seconds> on a copy of its seed corpus (tests/fuzz/corpus_*), the trajectory harness also on a seed made
# by this build from the harness's own scene (fuzz_seed.cpp: it cannot go stale when the scene or the
# format changes). Any crash, leak or UB report fails, and so does a run whose final coverage stays below
# its floor (a corpus refused at its first field check covers about 330 points; 30 s from a current seed reached 2,348).
# Usage: run.sh <source folder> <build folder> <seconds per harness>
set -eu
src=$1; build=$2; secs=$3
[ -n "$build" ] || { echo "run.sh: no build folder given"; exit 1; }
sh "$src/scripts/configure.sh" "$build" -S "$src" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DMILLVIZ_FUZZ=ON > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target millviz_fuzz_scene millviz_fuzz_trajectory millviz_fuzz_seed > "$build.build.log" 2>&1 \
  || { tail -30 "$build.build.log"; exit 1; }
# The trajectory harness writes each input to a file in the temporary folder: one of the build's own,
# emptied here, so that no run leaves files behind elsewhere.
export TMPDIR="$build/tmp"; rm -rf "$TMPDIR"; mkdir -p "$TMPDIR"
# One harness: its corpus copied, then fuzzed for <seconds>; its messages into $build/fuzz_<h>.summary.
fuzz_one() {
  h=$1; work="$build/corpus_$h"; rm -rf "$work"; mkdir -p "$work"
  cp "$src/tests/fuzz/corpus_$h"/* "$work"/ 2>/dev/null || true
  [ "$h" = trajectory ] && { "$build/tests/fuzz/millviz_fuzz_seed" "$work/current-scene.payload" || return 1; }
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 "$build/tests/fuzz/millviz_fuzz_$h" -max_total_time="$secs" \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/${h}_" "$work" > "$build/fuzz_$h.log" 2>&1 \
    || { echo "FAIL: fuzz_$h"; tail -40 "$build/fuzz_$h.log"; return 1; }
  grep -E 'stat::number_of_executed_units' "$build/fuzz_$h.log" | sed "s/^/fuzz_$h: /"
  cov=$(grep -oE 'cov: [0-9]+' "$build/fuzz_$h.log" | tail -1 | cut -d' ' -f2)
  floor=$([ "$h" = trajectory ] && echo 2000 || echo 800)  # [coverage points] libFuzzer's final "cov:"; 30 s runs reached 2348 and 965
  echo "fuzz_$h: coverage $cov points (floor $floor)"
  [ -n "$cov" ] && [ "$cov" -ge "$floor" ] || { echo "FAIL: fuzz_$h covered ${cov:-no} points, below its floor $floor: the corpus is refused early"; return 1; }
}
# The two harnesses at once, one process each (libFuzzer runs on one core), so the run takes <seconds>.
fuzz_one scene > "$build/fuzz_scene.summary" 2>&1 & scene_pid=$!
fuzz_one trajectory > "$build/fuzz_trajectory.summary" 2>&1 & trajectory_pid=$!
ok=1
wait "$scene_pid" || ok=0
wait "$trajectory_pid" || ok=0
cat "$build/fuzz_scene.summary" "$build/fuzz_trajectory.summary"
[ "$ok" = 1 ] || exit 1
echo "ok: both harnesses ran without a crash, leak or UB report"
