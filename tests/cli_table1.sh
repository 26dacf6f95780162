#!/bin/sh
# `millviz table1 --keys` on a small charge (docs/commands.md): sixteen runs from three trajectories, each
# trajectory simulated once, and the same outputs whether the runs go one after another with two engine
# threads (--threads 2) or, with one engine thread, the 14.6 Hz trajectory's runs beside the other two
# trajectories' on a second thread; a keys file that names a missing file, has a base key or a bad value
# is refused naming the file (and line), with nothing written. Usage: cli_table1.sh <millviz> <scratch>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"
fail=0
# 1000 particles, the design reading, a 0.2 s horizon and alpha_min = 0.05: once a run with the largest rate
# ignites, the low threshold makes it spread whatever the trajectory's bits (with the runs' own 0.3, whether
# one spreads within 0.2 s hung on the seed's trajectory and changed with the engine's arithmetic)
printf '# every Table 1 run with a small charge and alpha_min = 0.05, so that the fastest runs spread within 0.2 s\n[charge]\nparticle_count = 1000\n[contacts]\nreading = "design"\n[integration]\nseed = 1\n[reaction]\nmax_time_s = 0.2\nalpha_min = 0.05\n[output]\nsnapshot_times_s = []\nhistogram_times_s = []\n' > "$tmp/keys.toml"
MILLVIZ_CACHE_DIR="$tmp/cache-a" "$bin" table1 --keys "$tmp/keys.toml" --out "$tmp/a" > "$tmp/log-a" 2>&1 || { echo "FAIL: table1 (one engine thread) exited with $?"; cat "$tmp/log-a"; fail=1; }
if [ "$(nproc)" -gt 1 ]; then  # the progress line names the second thread's share
  grep -q "the other trajectories' 7 runs" "$tmp/log-a" || { echo "FAIL: with one engine thread the runs did not go on two threads"; fail=1; }
fi
MILLVIZ_CACHE_DIR="$tmp/cache-b" "$bin" table1 --keys "$tmp/keys.toml" --out "$tmp/b" --threads 2 --no-progress > "$tmp/log-b" 2>&1 || { echo "FAIL: table1 --threads 2 exited with $?"; cat "$tmp/log-b"; fail=1; }
rows=$(tail -n +2 "$tmp/a/table1.csv" | cut -d, -f1 | tr '\n' ' ')
want="run01 run02 run03 run04 run05 run06 run07 run08 run09 run10 run11 run12 run13 run14 run15 run16 "
[ "$rows" = "$want" ] || { echo "FAIL: table1.csv rows are '$rows'"; fail=1; }
n=$(grep -c '"simulated by this run"' "$tmp/a/table1.csv")
[ "$n" -eq 3 ] || { echo "FAIL: $n runs simulated a trajectory, expected 3 (one per frequency)"; fail=1; }
# the 0.5 crossing (column 7) of at least one run: the table is not all empty
spread=$(tail -n +2 "$tmp/a/table1.csv" | cut -d, -f7 | grep -c .)
[ "$spread" -ge 1 ] || { echo "FAIL: no run reached alpha_cum = 0.5; the test checks nothing"; fail=1; }
# the same table apart from the wall times (column 11), and every run's data files byte for byte
cut -d, -f1-10,12- "$tmp/a/table1.csv" > "$tmp/ta"; cut -d, -f1-10,12- "$tmp/b/table1.csv" > "$tmp/tb"
cmp -s "$tmp/ta" "$tmp/tb" || { echo "FAIL: table1.csv differs between the two thread layouts"; diff "$tmp/ta" "$tmp/tb" | head; fail=1; }
files=0
for f in "$tmp"/a/run*/*.csv; do
  g="$tmp/b/${f#"$tmp/a/"}"
  cmp -s "$f" "$g" || { echo "FAIL: ${f#"$tmp/a/"} differs between the two thread layouts"; fail=1; }
  files=$((files + 1))
done
[ "$files" -ge 64 ] || { echo "FAIL: only $files run CSVs compared"; fail=1; }
grep -q 'particle_count = 1000' "$tmp/a/table1-scenes/run07.toml" && head -1 "$tmp/a/table1-scenes/run07.toml" | grep -q '^base = "run07"$' ||
  { echo "FAIL: the variant scene run07.toml is not base = run07 plus the keys"; fail=1; }
# refused keys files: exit 2, the file (and line) named, no output folder filled
printf 'base = "run01"\n' > "$tmp/base.toml"
printf '[charge]\nparticle_count = -10\n' > "$tmp/bad.toml"
for c in "missing.toml|no such keys file" "base.toml|base.toml:1: key base is not accepted" "bad.toml|bad.toml:2: key [charge] particle_count = -10 is out of range"; do
  k=${c%%|*}; m=${c#*|}
  MILLVIZ_CACHE_DIR="$tmp/cache-c" "$bin" table1 --keys "$tmp/$k" --out "$tmp/c-$k" --no-progress > "$tmp/log-c" 2>&1; rc=$?
  [ "$rc" -eq 2 ] || { echo "FAIL: --keys $k: exit $rc, expected 2"; fail=1; }
  grep -qF "$m" "$tmp/log-c" || { echo "FAIL: --keys $k: message lacks '$m':"; cat "$tmp/log-c"; fail=1; }
  [ -z "$(ls -A "$tmp/c-$k" 2>/dev/null)" ] || { echo "FAIL: --keys $k wrote into its output folder"; fail=1; }
done
[ $fail = 0 ] && echo "ok: 16 runs from 3 trajectories, $files CSVs and the table the same for both thread layouts; bad keys files refused"
exit $fail
