#!/bin/sh
# millviz ensemble (docs/clusters.md): two runs sharing a trajectory, three seeds, two workers, the literal
# reading (its small charge spreads within the short horizon in a seed; stated, not the default). A run
# killed halfway and resumed gives the same outputs, bit for bit, as one in one go; the seeds give other
# realisations; finished trajectories leave the cache; the same ensemble as a plan (--plan), its tasks run
# with millviz task and merged with millviz collect, gives the same files. Usage: cli_ensemble.sh <millviz> <scratch folder>
set -eu
bin=$1; tmp=$2; here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp"
for r in run01 run04; do
  printf 'base = "%s"\n[charge]\nparticle_count = 300\n[reaction]\nmax_time_s = 0.25\n[output]\nsnapshot_times_s = []\nhistogram_times_s = []\n' "$r" > "$r-small.toml"
done
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" ensemble run01-small.toml run04-small.toml --seeds 3 --reading literal --jobs 2 --out a --no-progress > a.log 2>&1
# the same, checkpointing after every chunk of the trajectory (--checkpoint-every 0), killed (with its
# workers) once a trajectory checkpoint is in the cache, then resumed: at least one trajectory must be
# extended from its checkpoint
MILLVIZ_CACHE_DIR="$tmp/cache-b" "$bin" ensemble run01-small.toml run04-small.toml --seeds 3 --reading literal --jobs 2 --out b --no-progress --checkpoint-every 0 > b1.log 2>&1 &
pid=$!
i=0; while [ -z "$(find cache-b -name '*.traj' 2> /dev/null | head -1)" ] && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done
kill -TERM "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
sleep 0.5
n=$(find b/runs -name manifest.json 2>/dev/null | wc -l)
ck=$(find cache-b -name '*.traj' 2> /dev/null | wc -l)
echo "killed with $n of 6 runs done and $ck trajectory checkpoints in the cache"
[ "$n" -lt 6 ] || { echo "FAIL: the ensemble finished before it was killed; the test proves nothing"; exit 1; }
[ "$ck" -ge 1 ] || { cat b1.log; echo "FAIL: no trajectory checkpoint in the cache when killed; nothing to resume"; exit 1; }
MILLVIZ_CACHE_DIR="$tmp/cache-b" "$bin" ensemble run01-small.toml run04-small.toml --seeds 3 --reading literal --jobs 2 --out b --no-progress > b2.log 2>&1
grep -l '"source": "cache, extended by this run"' $(find b/runs -name manifest.json) > /dev/null ||
  { echo "FAIL: no run of the resumed ensemble was extended from a checkpoint"; exit 1; }
for f in ensemble_runs.csv ensemble_summary.csv ensemble_pooled.csv; do
  cmp a/$f b/$f || { echo "FAIL: $f differs between the uninterrupted and the resumed ensemble"; exit 1; }
done
# every file of every run folder (manifests without their timing and provenance fields)
python3 "$here/compare_runs.py" a/runs b/runs || { echo "FAIL: the resumed ensemble's run folders differ"; exit 1; }
for f in ensemble.md claims.json; do
  cmp a/$f b/$f || { echo "FAIL: $f differs between the uninterrupted and the resumed ensemble"; exit 1; }
done
python3 "$here/check_summary.py" a || { echo "FAIL: ensemble_summary.csv is not what its runs give"; exit 1; }
rows=$(tail -n +2 a/ensemble_runs.csv | wc -l)
[ "$rows" -eq 6 ] || { echo "FAIL: $rows rows in ensemble_runs.csv, expected 6"; exit 1; }
# the comparisons above cover a spreading reaction only if some run spread (with this scene: seed 3's run01)
spread=0
for f in a/runs/literal/*/*/ignition.csv; do [ "$(tail -n +2 "$f" | wc -l)" -ge 10 ] && spread=$((spread + 1)); done
[ "$spread" -ge 1 ] || { echo "FAIL: no run of the ensemble has 10 ignitions; the comparisons check no reaction"; exit 1; }
if cmp -s a/runs/literal/seed1/run01-small/impacts.csv a/runs/literal/seed2/run01-small/impacts.csv; then
  echo "FAIL: seeds 1 and 2 gave the same trajectory"; exit 1
fi
left=$(find cache-a -name '*.traj' | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: $left trajectories left in the cache after their runs were written"; exit 1; }
# the same ensemble as a plan, its tasks run one by one with millviz task, then collected: the same files
"$bin" ensemble run01-small.toml run04-small.toml --seeds 3 --reading literal --plan p > p.log 2>&1 || { cat p.log; echo "FAIL: ensemble --plan"; exit 1; }
[ -e p/runs ] && { echo "FAIL: ensemble --plan ran something"; exit 1; }
grep -q '"cache": "cache"' p/plan.json || { echo "FAIL: the plan's cache is not DIR/cache"; exit 1; }
rc=0; "$bin" collect p > c0.log 2>&1 || rc=$?
[ "$rc" -eq 1 ] || { cat c0.log; echo "FAIL: collect of a plan with no task run exited $rc, expected 1"; exit 1; }
n=$(grep -c '"index"' p/plan.json)
[ "$n" -eq 3 ] || { echo "FAIL: $n tasks in the plan, expected 3 (one per seed)"; exit 1; }
for i in 2 0 1; do "$bin" task p $i > t$i.log 2>&1 || { cat t$i.log; echo "FAIL: millviz task p $i"; exit 1; }; done
"$bin" task p 1 > t1b.log 2>&1 && grep -q "already done" t1b.log || { cat t1b.log; echo "FAIL: a finished task ran again"; exit 1; }
"$bin" collect p > c1.log 2>&1 || { cat c1.log; echo "FAIL: millviz collect p"; exit 1; }
for f in ensemble_runs.csv ensemble_summary.csv ensemble_pooled.csv ensemble.md; do
  cmp a/$f p/$f || { echo "FAIL: $f of the collected plan differs from the local ensemble's"; exit 1; }
done
for d in $(cd a/runs && find . -name manifest.json | xargs -n1 dirname); do
  for f in $(cd "a/runs/$d" && find . -type f ! -name manifest.json); do
    cmp "a/runs/$d/$f" "p/runs/$d/$f" || { echo "FAIL: $d/$f differs between the local ensemble and the plan's tasks"; exit 1; }
  done
done
left=$(find p/cache -name '*.traj' | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: $left trajectories left in the plan's cache"; exit 1; }
echo "ok: resumed ensemble identical to the uninterrupted one; seeds differ; cache emptied; plan, tasks and collect give the same files"
