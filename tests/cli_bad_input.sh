#!/bin/sh
# CLI contract for bad input: exit status 2, a message naming the file and key, nothing written.
# Usage: cli_bad_input.sh <millviz binary> <broken scenes folder> <scratch folder>
set -u
bin=$1; broken=$2; tmp=$3
rm -rf "$tmp"; mkdir -p "$tmp"
export MILLVIZ_CACHE_DIR="$tmp/cache"
fail=0
nothing() {  # folder...: none of them exists, nor the cache
  for d in "$@" "$MILLVIZ_CACHE_DIR"; do
    [ -e "$d" ] && { echo "FAIL: $d was created by a bad-input run"; fail=1; }
  done
}
check() {  # expected-status expected-text args...
  want=$1; text=$2; shift 2
  "$bin" "$@" >"$tmp/stdout" 2>"$tmp/stderr"; got=$?
  if [ "$got" != "$want" ]; then echo "FAIL: millviz $*: exit $got, expected $want"; cat "$tmp/stderr"; fail=1; fi
  if ! grep -qF -- "$text" "$tmp/stderr"; then echo "FAIL: millviz $*: stderr lacks '$text'"; cat "$tmp/stderr"; fail=1; fi
}
check 2 "unknown key [vial] radius_mm" run "$broken/unknown_key.toml" --out "$tmp/out1"
check 2 "out of range" run "$broken/out_of_range.toml" --out "$tmp/out2"
check 2 "--threads" run run01 --threads 0 --out "$tmp/out3"
check 2 "--t-end" run run01 --t-end -1 --out "$tmp/out4"
check 2 "work with --seeds N" figures all --reading design --out "$tmp/outfig"
nothing "$tmp/outfig"
check 2 "neither an embedded scene" run run99 --out "$tmp/out5"
check 2 "is beyond the run's horizon" run run01 --t-end 0.01 --at 0.5 --out "$tmp/out8"
# a scene error that only the initial array shows (it does not fit the vial)
printf 'base = "run01"\n[charge]\nparticle_count = 200000\n' > "$tmp/huge.toml"
check 2 "does not fit the vial" run "$tmp/huge.toml" --out "$tmp/out10"
# a file with several errors reports all of them at once, each with file:line
printf 'base = "run01"\n[charge]\nparticle_count = -5\n[integration]\ndt_s = "fast"\n[vial]\nradius_mm = 3\n[reaction]\nalpha_min = 0.9\n' > "$tmp/multi.toml"
check 2 "multi.toml:3: key [charge] particle_count = -5 is out of range" run "$tmp/multi.toml" --out "$tmp/out11"
for text in 'multi.toml:5: key [integration] dt_s = "fast" must be a number' "multi.toml:9: key [reaction] alpha_min" "multi.toml:7: unknown key [vial] radius_mm"; do
  grep -qF -- "$text" "$tmp/stderr" || { echo "FAIL: the several-errors file does not report '$text'"; cat "$tmp/stderr"; fail=1; }
done
# a state that turns non-finite mid-run (the stiff suite's case, short, so that the sanitized suite covers
# the path too): exit 4, the message names the step and the particle, the outputs so far and the
# checkpoint for inspection written
printf 'base = "run01"\n[charge]\nparticle_count = 200\n[reaction]\nenabled = false\n[output]\nsnapshot_times_s = []\nhistogram_times_s = []\n' > "$tmp/nonfinite.toml"
check 4 "non-finite at step" run "$tmp/nonfinite.toml" --t-end 0.02 --inject-nonfinite-at 0.01 --no-cache --out "$tmp/out_nf"
grep -qE "particle [0-9]+ (x|vx)" "$tmp/stderr" || { echo "FAIL: non-finite: the particle is not named"; cat "$tmp/stderr"; fail=1; }
[ -s "$tmp/out_nf/nonfinite-checkpoint.traj" ] && [ -s "$tmp/out_nf/manifest.json" ] || { echo "FAIL: non-finite: checkpoint or manifest missing"; fail=1; }
check 2 "--vial scaled needs --particles N" bench --vial scaled
check 2 "--vial: wide not in" bench --particles 10 --vial wide
check 2 "--gl: vulkan not in" run run01 --gl vulkan --out "$tmp/out13"
nothing "$tmp/out13"
# an odd frame size: the key, the file and its line, nothing created
printf 'base = "run01"\n[render]\nwidth_px = 1281\n' > "$tmp/odd.toml"
check 2 "odd.toml:3: key [render] width_px = 1281 must be even" run "$tmp/odd.toml" --video --out "$tmp/out14"
nothing "$tmp/out14"
# table1 --keys with a bad key: reported in the keys file at its line, no output folder
printf '[charge]\nparticle_cont = 10\n' > "$tmp/badkeys.toml"
check 2 "badkeys.toml:2: unknown key [charge] particle_cont" table1 --keys "$tmp/badkeys.toml" --out "$tmp/out15"
nothing "$tmp/out15"
# render --at beyond the scene's horizon is refused as run --at is
check 2 "--at 5 is beyond the scene's horizon 2 s" render run01 --at 5 --out "$tmp/out16"
nothing "$tmp/out16"
# an unknown command is reported as such, not as an unknown scene
check 2 "unknown command \"frobnicate\"" frobnicate
# report: an outputs folder that does not exist
check 2 "--out $tmp/out12: no such folder" report --out "$tmp/out12"
nothing "$tmp/out12"
nothing "$tmp/out1" "$tmp/out2" "$tmp/out3" "$tmp/out4" "$tmp/out5" "$tmp/out8" "$tmp/out10" "$tmp/out11"
# an unwritable output folder (a file where the folder should be)
: > "$tmp/afile"
check 2 "output folder" run run01 --t-end 0.0001 --out "$tmp/afile/sub"
# an explicit scheme beyond its limit is refused with the stable dt
printf 'base = "run01"\n[contacts]\nreading = "literal"\n[integration]\nwall_scheme = "explicit"\n' > "$tmp/lit.toml"
check 3 "largest stable dt = 2.52" run "$tmp/lit.toml" --out "$tmp/out6"
check 3 "largest stable dt = 2.52" check "$tmp/lit.toml"
nothing "$tmp/out6" "$tmp/afile/sub"
# plans, tasks and collect (docs/clusters.md "On a cluster"): the flag or file and the accepted range, nothing written
check 2 "--max-running: Value 0 not in range 1 to 100000" ensemble run01 --seeds 2 --slurm "$tmp/s1" --max-running 0
check 2 "--time \"2h\" is not a Slurm time" ensemble run01 --seeds 2 --slurm "$tmp/s2" --time 2h
check 2 "--partition requires --slurm" ensemble run01 --seeds 2 --partition short --out "$tmp/s3"
check 2 "neither an embedded scene" ensemble run99 --seeds 2 --plan "$tmp/s4"
check 2 "contains whitespace" ensemble run01 --seeds 2 --slurm "$tmp/s 5"
nothing "$tmp/s1" "$tmp/s2" "$tmp/s3" "$tmp/s4" "$tmp/s 5"
check 2 "plan.json: no such file" task "$tmp" 0
check 2 "plan.json: no such file" collect "$tmp"
"$bin" ensemble run01 --seeds 2 --plan "$tmp/plan" > /dev/null 2>&1 || { echo "FAIL: ensemble --plan"; fail=1; }
check 2 "task index 2 is out of range: $tmp/plan/plan.json has 2 task(s); accepted range: 0 <= index <= 1" task "$tmp/plan" 2
check 2 "accepted range: 0 <= index <= 1" task "$tmp/plan" -1
nothing "$tmp/plan/tasks" "$tmp/plan/runs" "$tmp/plan/cache"
head -c 200 "$tmp/plan/plan.json" > "$tmp/plan/cut" && mv "$tmp/plan/cut" "$tmp/plan/plan.json"
check 2 "plan.json: not valid JSON" task "$tmp/plan" 0
check 2 "plan.json: not valid JSON" collect "$tmp/plan"
printf '{"format": "millviz ensemble plan", "format_version": 1, "cache": "cache", "threads": 0}\n' > "$tmp/plan/plan.json"
check 2 "plan.json: field threads: 0 is out of range; accepted range: integer 1 <= value <= 256" task "$tmp/plan" 0
nothing "$tmp/plan/tasks" "$tmp/plan/runs" "$tmp/plan/cache"
# a reaction that never ignites (no powder to compress) says so, with exit status 5
printf 'base = "run01"\n[charge]\nparticle_count = 0\n[reaction]\nmax_time_s = 0.2\n[output]\nsnapshot_times_s = []\n' > "$tmp/empty.toml"
check 5 "never ignited" run "$tmp/empty.toml" --out "$tmp/out7" --no-progress
grep -q '"end_reason": "no ball-base impact compressed a particle' "$tmp/out7/manifest.json" || { echo "FAIL: manifest lacks the no-ignition end reason"; fail=1; }
[ $fail = 0 ] && echo "all CLI bad-input checks passed"
exit $fail
