#!/bin/sh
# A run whose output folder fills up (a 1 MiB tmpfs, mounted by this test and unmounted by it, also on
# failure): exit status 1 (runtime failure, not bad input) naming the file, the files written before it
# intact, no temporary file left, the cache untouched. Runs as root (mount). Usage: cli_full_disk.sh <millviz> <scratch>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp/disk"
if ! mount -t tmpfs -o size=1M tmpfs "$tmp/disk" 2>"$tmp/mount.err"; then
  echo "FAIL: cannot mount a tmpfs (this test needs root): $(cat "$tmp/mount.err")"; exit 1
fi
trap 'umount "$tmp/disk" 2>/dev/null' EXIT INT TERM
export MILLVIZ_CACHE_DIR="$tmp/cache"
fail=0
# a small run whose snapshots (about 150 KB each) overflow 1 MiB after a few files
printf 'base = "run01"\n[charge]\nparticle_count = 2000\n[reaction]\nenabled = false\n[integration]\nt_end_s = 0.01\n[output]\nsnapshot_times_s = [0.0, 0.001, 0.002, 0.003, 0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.01]\nhistogram_times_s = []\n' > "$tmp/full.toml"
# first, a cache entry to be left untouched
"$bin" run "$tmp/full.toml" --out "$tmp/ok" --no-progress > "$tmp/ok.log" 2>&1 || { echo "FAIL: the run does not work on a normal disk"; cat "$tmp/ok.log"; exit 1; }
before=$(cd "$tmp/cache" && sha256sum *.traj)
"$bin" run "$tmp/full.toml" --out "$tmp/disk/out" --no-progress > "$tmp/full.log" 2>&1
rc=$?
[ "$rc" -eq 1 ] || { echo "FAIL: exit status $rc on a full disk, expected 1"; fail=1; }
grep -q "No space left on device" "$tmp/full.log" || { echo "FAIL: the message does not say the disk is full"; fail=1; }
grep -q "$tmp/disk/out/" "$tmp/full.log" || { echo "FAIL: the message does not name the file"; fail=1; }
left=$(find "$tmp/disk" -name '.*tmp-*' | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: $left temporary files left on the full disk"; fail=1; }
n=0
for f in $(cd "$tmp/disk/out" && find . -type f -name '*.vtk' | sort); do
  cmp -s "$tmp/disk/out/$f" "$tmp/ok/$f" || { echo "FAIL: $f written before the disk filled up differs from the normal run"; fail=1; }
  n=$((n + 1))
done
[ "$n" -ge 1 ] || { echo "FAIL: no file was written before the disk filled up; the test proves nothing"; fail=1; }
after=$(cd "$tmp/cache" && sha256sum *.traj)
[ "$before" = "$after" ] || { echo "FAIL: the cache changed"; fail=1; }
[ $fail = 0 ] && echo "ok: full disk: exit 1, $n files intact, no temporary file, cache untouched"
exit $fail
