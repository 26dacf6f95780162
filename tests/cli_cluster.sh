#!/bin/sh
# An ensemble through a real one-node Slurm cluster on localhost (docs/clusters.md "On a cluster"), started and
# stopped by this script (its own munged, slurmctld and slurmd, by pid, in a trap that also runs on
# failure; a private munge socket and free ports, so a cluster already running here is left alone).
# Four trajectories (two runs sharing each, 300 particles, 0.4 s): the plan goes to Slurm with --submit;
# array index 1 is cancelled with scancel once it has saved a checkpoint, and task 3 fails (a file stands
# where its run folder goes); `collect` names both with their reasons, writes nothing and exits non-zero;
# `collect --resubmit` writes an array of only those, run with sbatch --wait; task 1 resumes from its
# checkpoint; then the collected outputs equal a local `millviz ensemble` of the same inputs bit for bit.
# Then a small study (docs/studies.md) goes to the same cluster with `study --slurm --submit` (one array per
# point) and, collected by `millviz study` once the arrays ran, equals the same study run locally.
# Usage: cli_cluster.sh <millviz binary> <scratch folder>
set -u
bin=$1; tmp=$2; here=$(cd "$(dirname "$0")" && pwd)
case $bin in /*) ;; *) bin=$PWD/$bin ;; esac
case $tmp in /*) ;; *) tmp=$PWD/$tmp ;; esac
fail() { echo "FAIL: $*"; exit 1; }
for t in munged slurmctld slurmd sbatch squeue scancel sinfo setpriv python3; do
  command -v "$t" > /dev/null 2>&1 || [ -x "/usr/sbin/$t" ] || fail "$t is not installed (scripts/install-deps.sh installs slurm-wlm and munge)"
done
[ "$(id -u)" = 0 ] || fail "the cluster's daemons need root (slurmd runs jobs as their user, munged as user munge)"
[ -r /etc/munge/munge.key ] || fail "no /etc/munge/munge.key (the munge package creates it)"
PATH=$PATH:/usr/sbin
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp" || exit 1

# ---- the cluster, in a private folder (munged needs every folder above its socket to be searchable) ----
run=$(mktemp -d "${TMPDIR:-/tmp}/millviz-slurm.XXXXXX") || fail "mktemp"
chmod 755 "$run"
pids=""     # started here, in order: munged slurmctld slurmd
stop() {
  if [ -n "${SLURM_CONF:-}" ]; then  # every job of this private cluster is this test's
    for j in $(squeue -h -o %A 2> /dev/null); do scancel "$j" 2> /dev/null; done
    i=0; while [ -n "$(squeue -h 2> /dev/null)" ] && [ $i -lt 100 ]; do sleep 0.2; i=$((i + 1)); done
  fi
  rev=""
  for p in $pids; do rev="$p $rev"; done
  for p in $rev; do
    kill "$p" 2> /dev/null
    i=0
    while kill -0 "$p" 2> /dev/null && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
    kill -9 "$p" 2> /dev/null
  done
  rm -rf "$run"
}
trap stop EXIT
trap 'exit 1' INT TERM HUP
mkdir -p "$run/munge" "$run/state" "$run/spool" "$run/log"
chown munge:munge "$run/munge"; chmod 755 "$run/munge"
sock=$run/munge/munge.socket.2
setpriv --reuid munge --regid munge --init-groups munged --foreground --socket="$sock" --pid-file="$run/munge/munged.pid" \
  --log-file="$run/munge/munged.log" --seed-file="$run/munge/munged.seed" > "$run/log/munged.out" 2>&1 &
pids="$pids $!"
i=0; while [ ! -S "$sock" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
[ -S "$sock" ] || { cat "$run/log/munged.out"; fail "munged did not start"; }
ports=$(python3 -c 'import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(" ".join(str(x.getsockname()[1]) for x in s))')
set -- $ports
cat > "$run/slurm.conf" << EOF
ClusterName=millviztest
SlurmctldHost=localhost
SlurmctldPort=$1
SlurmdPort=$2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
KillWait=5
SchedulerParameters=sched_interval=1
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
StateSaveLocation=$run/state
SlurmdSpoolDir=$run/spool
SlurmctldPidFile=$run/slurmctld.pid
SlurmdPidFile=$run/slurmd.pid
SlurmctldLogFile=$run/log/slurmctld.log
SlurmdLogFile=$run/log/slurmd.log
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$run/slurm.conf"
slurmctld -D -i > "$run/log/slurmctld.out" 2>&1 &
pids="$pids $!"
sleep 1
slurmd -D -N localhost > "$run/log/slurmd.out" 2>&1 &
pids="$pids $!"
i=0; while ! sinfo -h -o %T 2> /dev/null | grep -q idle && [ $i -lt 150 ]; do sleep 0.2; i=$((i + 1)); done
sinfo -h -o %T 2> /dev/null | grep -q idle || { tail "$run"/log/*; fail "the one-node cluster did not come up"; }
echo "cluster up: $(sinfo -h -o '%P %D %T %C')"

# ---- the same ensemble locally and through Slurm ----
for r in run01 run04; do
  printf 'base = "%s"\n[charge]\nparticle_count = 300\n[reaction]\nmax_time_s = 0.4\n[output]\nsnapshot_times_s = []\nhistogram_times_s = [0.2]\n' "$r" > "$r-small.toml"
done
scenes="run01-small.toml run04-small.toml"
MILLVIZ_CACHE_DIR="$tmp/cache-local" "$bin" ensemble $scenes --seeds 4 --reading literal --jobs 2 --out local --no-progress > local.log 2>&1 ||
  { cat local.log; fail "local ensemble"; }
s=$tmp/s
"$bin" ensemble $scenes --seeds 4 --reading literal --slurm "$s" --partition test --time 10 --cpus-per-task 1 --max-running 2 \
  --checkpoint-every 0 > plan.log 2>&1 || { cat plan.log; fail "ensemble --slurm"; }
grep -q -- '--array=0-3%2' "$s/sweep.sbatch" || { cat "$s/sweep.sbatch"; fail "sweep.sbatch is not the array 0-3%2"; }
grep -q -- '--threads 1$' "$s/sweep.sbatch" || fail "sweep.sbatch does not pass --cpus-per-task to --threads"
# task 3 fails: a file where its first run folder goes
seed4=$(sed -n 's/.*"out": "\(runs\/literal\/seed4\/[^"]*\)".*/\1/p' "$s/plan.json" | head -1)
[ -n "$seed4" ] || fail "no seed-4 run in the plan"
mkdir -p "$(dirname "$s/$seed4")"; : > "$s/$seed4"
# the plan again with --submit: the same plan (nothing rewritten), submitted
"$bin" ensemble $scenes --seeds 4 --reading literal --slurm "$s" --partition test --time 10 --cpus-per-task 1 --max-running 2 \
  --checkpoint-every 0 --submit > submit.log 2>&1 || { cat submit.log; fail "ensemble --slurm --submit"; }
job=$(sed -n 's/^slurm job \([0-9][0-9]*\) submitted.*/\1/p' submit.log)
[ -n "$job" ] || { cat submit.log; fail "--submit printed no job id"; }
echo "submitted job $job"
# cancel index 1 once its trajectory has a checkpoint (checkpoints after every chunk)
i=0; traj=""
while [ -z "$traj" ] && [ $i -lt 600 ]; do
  traj=$(sed -n 's/^task 1 of 4 .*; trajectory \(.*\)$/\1/p' "$s/logs/task-1.log" 2> /dev/null)
  [ -z "$traj" ] && { sleep 0.05; i=$((i + 1)); }
done
[ -n "$traj" ] || { squeue; tail "$run/log/slurmctld.log"; fail "task 1 did not start within 30 s"; }
i=0; while [ ! -e "$traj" ] && [ $i -lt 400 ]; do sleep 0.025; i=$((i + 1)); done
[ -e "$traj" ] || fail "task 1 saved no checkpoint"
scancel "${job}_1"
# (tasks 0 and 2 run their trajectories to the end: 120 s, times the timeout scale of the sanitized build)
lim=$((120 * ${MILLVIZ_TIMEOUT_SCALE:-1}))
i=0; while [ -n "$(squeue -h -j "$job" 2> /dev/null)" ] && [ $i -lt $((5 * lim)) ]; do sleep 0.2; i=$((i + 1)); done
[ -z "$(squeue -h -j "$job" 2> /dev/null)" ] || { squeue; fail "the array did not end within $lim s"; }
grep -q CANCELLED "$s/logs/task-1.log" || { cat "$s/logs/task-1.log"; fail "task 1 was not cancelled (finished before?); the test proves nothing"; }
[ -e "$s/tasks/1/done.json" ] && fail "task 1 was cancelled halfway but left a done marker (collect would take it for done)"
for t in 0 2; do [ -e "$s/tasks/$t/done.json" ] || { cat "$s/logs/task-$t.log"; fail "task $t did not finish"; }; done

# collect names the two missing tasks, with their reasons, and writes nothing
rc=0; "$bin" collect "$s" > collect1.out 2> collect1.err || rc=$?
[ "$rc" -eq 1 ] || fail "collect exited $rc with tasks 1 and 3 missing, expected 1 (a runtime failure; anything else may be a crash)"
cat collect1.err
grep -q '^  task 1 (.*CANCELLED' collect1.err || fail "collect does not name task 1 with its log's cancellation"
grep -q '^  task 3 (.*failed with exit status 2: .*seed4' collect1.err || fail "collect does not name task 3 with its exit status and message"
grep -q '^  task 3 (.*millviz task 3: exit status 2' collect1.err || fail "collect does not show the end of task 3's log"
grep -q '^missing task indices: 1,3$' collect1.err || fail "collect does not list indices 1,3"
grep -q '^  task [02] ' collect1.err && fail "collect names a finished task"
for f in ensemble_runs.csv ensemble_summary.csv ensemble_pooled.csv ensemble.md; do
  [ -e "$s/$f" ] && fail "collect wrote $f with tasks missing"
done

# resubmit only those; run it with sbatch --wait
rm -f "$s/$seed4"
rc=0; "$bin" collect "$s" --resubmit > resubmit.out 2>&1 || rc=$?
[ "$rc" -eq 1 ] || fail "collect --resubmit exited $rc before the outputs were collected, expected 1"
grep -q -- '^#SBATCH --array=1,3%2$' "$s/resubmit.sbatch" || { cat "$s/resubmit.sbatch"; fail "resubmit.sbatch is not the array 1,3%2"; }
sbatch --wait "$s/resubmit.sbatch" > resubmit_job.out 2>&1 || { cat resubmit_job.out "$s"/logs/task-1.log "$s"/logs/task-3.log; fail "the resubmitted array failed"; }
"$bin" collect "$s" > collect2.out 2>&1 || { cat collect2.out; fail "collect after the resubmission"; }
cat collect2.out
first=$(sed -n 's/^    "\(runs\/[^"]*\)",\{0,1\}$/\1/p' "$s/tasks/1/done.json" | head -1)
grep -q '"source": "cache, extended by this run"' "$s/$first/manifest.json" ||
  { grep '"source"' "$s/$first/manifest.json"; fail "the resubmitted task 1 did not resume from its checkpoint"; }

# bit for bit: every output of the local ensemble (manifests without their timing and provenance fields,
# and how far the shared trajectory had been recorded when each run was written, steps_recorded and
# proximity_intervals, which depend on where task 1 resumed)
strip() { grep -v -E '"(wall_time_s|dem_wall_time_s|particle_steps_per_s|replay_ms|peak_memory_bytes|scene_source|source|file|steps_simulated_by_this_run|steps_recorded|proximity_intervals)"' "$1"; }
n=0; bad=0
for f in $(cd local && find . -type f ! -name plan.json ! -path './tasks/*' | sort); do
  n=$((n + 1))
  case $f in
    */manifest.json) strip "local/$f" > m1; strip "$s/$f" > m2; cmp -s m1 m2 || { echo "FAIL: $f differs beyond timing, provenance and the recorded length of its trajectory"; diff m1 m2 | head; bad=1; } ;;
    *) cmp -s "local/$f" "$s/$f" || { echo "FAIL: $f differs between the local and the Slurm ensemble"; bad=1; } ;;
  esac
done
[ $n -ge 40 ] || fail "only $n files compared"
# and the other way: the Slurm ensemble has no run file the local one lacks
(cd local && find runs -type f | sort) > files_local; (cd "$s" && find runs -type f | sort) > files_slurm
cmp -s files_local files_slurm || { diff files_local files_slurm | head; fail "the Slurm ensemble's run files are not the local ensemble's"; }
[ $bad = 0 ] || exit 1
python3 "$here/check_summary.py" "$s" || fail "the collected ensemble_summary.csv is not what its runs give"

# ---- a study (docs/studies.md) through the same cluster: one array per point, then collected by the same command ----
cp "$here/study/tiny.toml" . && cp "$here/study/restitution.toml" st.toml
MILLVIZ_CACHE_DIR="$tmp/cache-st" "$bin" study st.toml --out st-local --jobs 2 --no-progress > st-local.log 2>&1 || { cat st-local.log; fail "local study"; }
"$bin" study st.toml --out st-slurm --slurm --partition test --time 10 --submit > st-submit.log 2>&1 || { cat st-submit.log; fail "study --slurm --submit"; }
[ "$(grep -c '^slurm job [0-9]* submitted' st-submit.log)" -eq 2 ] || { cat st-submit.log; fail "study --slurm --submit did not submit one array per point"; }
i=0; while [ -n "$(squeue -h 2> /dev/null)" ] && [ $i -lt $((5 * lim)) ]; do sleep 0.2; i=$((i + 1)); done
for p in p01 p02; do
  for t in 0 1; do [ -e "st-slurm/points/$p/tasks/$t/done.json" ] || { cat "st-slurm/points/$p/logs/task-$t.log"; fail "Slurm did not finish point $p task $t"; }; done
done
"$bin" study st.toml --out st-slurm --no-progress > st-collect.log 2>&1 || { cat st-collect.log; fail "collecting the Slurm study"; }
for f in study.csv points/p01/ensemble_runs.csv points/p02/ensemble_runs.csv points/p01/claims.json points/p02/claims.json; do
  cmp -s "st-local/$f" "st-slurm/$f" || fail "$f differs between the local study and the one run through Slurm"
done
echo "ok: $n files of the Slurm ensemble (one task cancelled, one failed, both resubmitted) equal the local ensemble's; the study through Slurm equals the local one"
