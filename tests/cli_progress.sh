#!/bin/sh
# Progress over a whole command (docs/commands.md "Progress") and numbers in messages. An ensemble of two small
# runs: in a log (stderr not a terminal) one line per change, "0 of 2 done" first and "2 of 2 done" last,
# no carriage return; on a terminal (script(1) gives one) a line refreshed in place; --no-progress: none.
# A run's summary line prints its simulated time with sensible digits. Usage: cli_progress.sh <millviz> <scratch>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp" || exit 1
export MILLVIZ_CACHE_DIR="$tmp/cache"
fail=0
printf 'base = "run01"\n[charge]\nparticle_count = 300\n[reaction]\nmax_time_s = 0.15\n[output]\nsnapshot_times_s = []\nhistogram_times_s = []\n' > small.toml
"$bin" ensemble small.toml --seeds 2 --out log > log.out 2> log.err
grep -q '^ensemble: 0 of 2 done, ' log.err || { echo "FAIL: no 'ensemble: 0 of 2 done' line in the log"; fail=1; }
last=$(grep '^ensemble: [0-9]* of 2 done' log.err | tail -1)
case "$last" in "ensemble: 2 of 2 done, "*) ;; *) echo "FAIL: the last progress line is '$last', expected '2 of 2 done'"; fail=1 ;; esac
if grep -q "$(printf '\r')" log.err; then echo "FAIL: carriage returns in a log (stderr not a terminal)"; fail=1; fi
if grep '^ensemble: 1 of 2 done' log.err | grep -qv 'ETA '; then echo "FAIL: a line with runs left has no ETA"; fail=1; fi
"$bin" ensemble small.toml --seeds 2 --out quiet --no-progress > quiet.out 2> quiet.err
if grep -q ' of 2 done' quiet.err; then echo "FAIL: progress lines with --no-progress"; fail=1; fi
# on a terminal: refreshed in place
if command -v script > /dev/null 2>&1; then
  script -qec "$bin ensemble small.toml --seeds 2 --out tty" tty.log > /dev/null 2>&1
  grep -q "$(printf '\r')ensemble: [0-9] of 2 done" tty.log || { echo "FAIL: no refreshed progress line on a terminal"; cat -A tty.log | head -5; fail=1; }
  script -qec "$bin run small.toml --t-end 0.03 --no-cache --out ttyrun" ttyrun.log > /dev/null 2>&1
  grep -q "t = 0.0300 s of 0.0300 (horizon 0.0300) .* steps/s .*ETA" ttyrun.log || { echo "FAIL: no run progress line on a terminal"; cat -A ttyrun.log | head -5; fail=1; }
else
  echo "note: script(1) not found, terminal mode not checked"
fi
# numbers in messages: 6000 steps x 5e-6 s is 0.030000000000000002 in binary; the message says 0.03
"$bin" run small.toml --t-end 0.03 --no-cache --no-progress --out run > run.out 2> run.err
grep -q ': 6000 steps, 0.03 s simulated; ' run.out || { echo "FAIL: summary line without sensible digits:"; cat run.out; fail=1; }
grep -q 'relaxation (t >= 0.137 s)' run.err || { echo "FAIL: the no-ignition message's time is not 0.137 s:"; cat run.err; fail=1; }
[ $fail -eq 0 ] && echo "OK: progress in a log, on a terminal, none with --no-progress; numbers with sensible digits"
exit $fail
