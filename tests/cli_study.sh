#!/bin/sh
# `millviz study` (docs/studies.md) on a small scene: two values of the ball-wall target restitution x two
# seeds. One study runs uninterrupted; a second, in another folder, is killed (SIGKILL to its process
# group) once its first point is collected and before the study ends, then run again: it resumes (the
# first point is not run again) and its study.csv, study.md and every point's ensemble outputs equal the
# uninterrupted study's bit for bit. A folder holding another study is refused; bad study files are refused
# with exit 2, naming file:line and what is accepted, with nothing written.
# Usage: cli_study.sh <millviz binary> <scratch folder>
set -u
bin=$1; tmp=$2; here=$(cd "$(dirname "$0")" && pwd)
case $bin in /*) ;; *) bin=$PWD/$bin ;; esac
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp" || exit 1
fail() { echo "FAIL: $*"; exit 1; }
export MILLVIZ_CACHE_DIR="$tmp/cache"
cp "$here/study/tiny.toml" "$here/study/restitution.toml" . && mv restitution.toml s.toml
"$bin" study s.toml --out a --no-progress > a.log 2>&1 || { cat a.log; fail "study exited $?"; }
for f in study.csv study.md study.toml study.json points/p01/claims.json points/p02/claims.json \
         plots/restitution__contacts_target_ball_wall_restitution.png plots/restitution__contacts_target_ball_wall_restitution.svg; do
  [ -s "a/$f" ] || fail "the study wrote no a/$f"
done
cmp -s s.toml a/study.toml || fail "study.toml is not a copy of the study file"
grep -q '^p01,.*,0.4,restitution,design,.*,true,' a/study.csv || fail "study.csv lacks p01's primary restitution row"
grep -q '| restitution | design | the median lies in \[0.45, 0.55\] at a point' a/study.md || fail "study.md lacks the prior of restitution"
# the target restitution moves the ball's effective one: p01 (0.4) below p02 (0.7)
python3 - a/study.csv << 'EOT' || fail "the effective restitution does not follow the target (p01: 0.4, p02: 0.7)"
import csv, sys
v = {r["point"]: float(r["value"]) for r in csv.DictReader(open(sys.argv[1])) if r["claim"] == "restitution" and r["primary"] == "true"}
print("effective restitution:", v)
sys.exit(0 if 0 < v["p01"] < v["p02"] else 1)
EOT

# killed after its first point, then resumed
setsid "$bin" study s.toml --out b --no-progress > b1.log 2>&1 &
pid=$!
# 60 s, times the timeout scale of the sanitized build (the first point takes about 20 s there)
lim=$((60 * ${MILLVIZ_TIMEOUT_SCALE:-1}))
i=0; while [ ! -e b/points/p01/claims.json ] && [ $i -lt $((20 * lim)) ]; do sleep 0.05; i=$((i + 1)); done
[ -e b/points/p01/claims.json ] || { cat b1.log; kill -9 "-$pid" 2> /dev/null; fail "the first point was not collected within $lim s"; }
kill -9 "-$pid" 2> /dev/null || fail "could not kill the study's process group"; wait "$pid" 2> /dev/null
[ -e b/study.csv ] && fail "the study ended before it was killed; the resumption proves nothing"
stamp() { find b/points/p01/runs -name manifest.json -exec stat -c '%n %Y.%y' {} + | sort; }
stamp > p01-before
"$bin" study s.toml --out b --no-progress > b2.log 2>&1 || { cat b2.log; fail "the resumed study exited $?"; }
stamp > p01-after
[ -s p01-before ] && cmp -s p01-before p01-after || fail "the resumed study wrote point 1's finished runs again"
grep -q 'ensemble: 2 runs' b2.log || { cat b2.log; fail "the resumed study did not go through its points"; }
strip() { grep -v -E '"(wall_time_s|dem_wall_time_s|particle_steps_per_s|replay_ms|peak_memory_bytes|source|steps_simulated_by_this_run|steps_recorded|proximity_intervals)"' "$1"; }
n=0
for f in study.csv study.md $(cd a && find points -type f \( -name '*.csv' -o -name claims.json -o -name ensemble.md \) | sort); do
  cmp -s "a/$f" "b/$f" || fail "$f differs between the uninterrupted and the resumed study"
  n=$((n + 1))
done
[ $n -ge 20 ] || fail "only $n files compared"
# a scene file in `runs` is named relative to the study file, whatever the working folder (plan only)
(cd / && "$bin" study "$tmp/s.toml" --slurm --out "$tmp/elsewhere" > "$tmp/elsewhere.log" 2>&1) || { cat elsewhere.log; fail "the study from another folder"; }
grep -qF "base = \\\"$tmp/tiny.toml\\\"" elsewhere/points/p01/plan.json || { grep -m1 '"scene"' elsewhere/points/p01/plan.json; fail "the plan's members do not name tiny.toml next to the study file"; }
# another study in the same folder is refused, and nothing of the first is touched
sed 's/0.4, 0.7/0.3, 0.6/' s.toml > other.toml
rc=0; "$bin" study other.toml --out a --no-progress > o.log 2>&1 || rc=$?
[ $rc -eq 2 ] && grep -q 'holds another study' o.log || { cat o.log; fail "another study in a's folder: exit $rc"; }
cmp -s s.toml a/study.toml || fail "the refused study overwrote a/study.toml"

# bad study files: exit 2, the message, no folder
bad() {  # name, text, expected message
  printf '%s' "$2" > "$1.toml"
  rc=0; "$bin" study "$1.toml" --out "out-$1" --no-progress > "$1.log" 2>&1 || rc=$?
  [ $rc -eq 2 ] || { cat "$1.log"; fail "$1: exit $rc, expected 2"; }
  grep -qF -- "$3" "$1.log" || { cat "$1.log"; fail "$1: message lacks '$3'"; }
  [ -e "out-$1" ] && fail "$1: the refused study wrote its folder"
  return 0
}
head='description = "x"\nruns = ["tiny.toml"]\n'
claim='[[claims]]\nid = "at_walls"\nexplains = "agrees"\n'
bad unknown "$(printf "${head}seed = 2\n[vary]\n\"integration.dt_s\" = [5e-6]\n$claim")" "unknown.toml:3: unknown key seed"
bad value "$(printf "${head}[vary]\n\"kinematics.frequency_hz\" = [14.6, 500.0]\n$claim")" "value.toml:4: point p02 (kinematics.frequency_hz = 500)"
bad range "$(printf "${head}[vary]\n\"kinematics.frequency_hz\" = [14.6, 500.0]\n$claim")" "frequency_hz = 500 is out of range; accepted range: 0 < value <= 100 [Hz]"
bad claim "$(printf "${head}[vary]\n\"integration.dt_s\" = [5e-6]\n[[claims]]\nid = \"walls\"\nexplains = \"agrees\"\n")" "claim.toml:6: [[claims]] id must name a claim"
bad prior "$(printf "${head}[vary]\n\"integration.dt_s\" = [5e-6]\n[[claims]]\nid = \"at_walls\"\n")" "explains must be \"agrees\""
bad seedkey "$(printf "${head}[vary]\n\"integration.seed\" = [1, 2]\n$claim")" "\"integration.seed\" is set by the study itself"
bad nokey "$(printf "${head}[vary]\n\"dt_s\" = [5e-6]\n$claim")" "name a scene key as \"section.key\""
bad missing "" "missing.toml: description"
[ -e nofile.toml ] && rm nofile.toml
rc=0; "$bin" study nofile.toml --no-progress > nf.log 2>&1 || rc=$?
[ $rc -eq 2 ] && grep -q 'nofile.toml: no such study file' nf.log || { cat nf.log; fail "a missing study file: exit $rc"; }
echo "ok: the study's outputs; runs named relative to the study file; killed after point 1 and resumed, $n files equal the uninterrupted study's; another study and 8 bad files refused"
