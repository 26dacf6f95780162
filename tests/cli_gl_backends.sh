#!/bin/sh
# The GL back ends from the command line (docs/outputs.md "Video and stills"): --gl osmesa and --gl egl give the
# same still and video bytes and say in the manifest which drew; where libOSMesa cannot be loaded (as on
# Mesa >= 25.1; here a broken libOSMesa first on LD_LIBRARY_PATH) --gl auto falls back to EGL with the same
# bytes, and --gl osmesa fails (exit 1) naming libOSMesa. Usage: cli_gl_backends.sh <millviz> <scratch>
set -u
bin=$1; tmp=$2
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp" || exit 1
export MILLVIZ_CACHE_DIR="$tmp/cache" GALLIUM_DRIVER=llvmpipe LP_NUM_THREADS=1
fail=0
printf 'base = "run01"\n[charge]\nparticle_count = 300\n[output]\nsnapshot_times_s = []\nhistogram_times_s = []\n[render]\nwidth_px = 320\nheight_px = 180\n[video]\nframe_interval_s = 0.005\n' > small.toml
gl() {  # manifest folder -> "<video gl>|<stills gl>"
  python3 -c "import json,sys; m=json.load(open(sys.argv[1]+'/manifest.json'))['images']; print(m['video']['gl'].split(':')[0] + '|' + m['stills']['gl'].split(':')[0])" "$1"
}
for b in osmesa egl; do
  "$bin" run small.toml --t-end 0.03 --at 0.02 --video --gl $b --out $b --no-progress > $b.log 2>&1
  [ -f $b/small.mp4 ] || { echo "FAIL: --gl $b wrote no video"; cat $b.log; fail=1; }
  [ "$(gl $b)" = "$b|$b" ] || { echo "FAIL: --gl $b: the manifest says $(gl $b)"; fail=1; }
done
cmp -s osmesa/small.mp4 egl/small.mp4 || { echo "FAIL: the MP4 differs between osmesa and egl"; fail=1; }
cmp -s osmesa/still_t0.02.png egl/still_t0.02.png || { echo "FAIL: the still differs between osmesa and egl"; fail=1; }
# no loadable libOSMesa
mkdir -p noosmesa
for n in libOSMesa.so.8 libOSMesa.so.6 libOSMesa.so; do echo "not a library" > noosmesa/$n; done
LD_LIBRARY_PATH="$tmp/noosmesa" "$bin" run small.toml --t-end 0.03 --at 0.02 --video --gl auto --out auto --no-progress > auto.log 2>&1
[ "$(gl auto 2>/dev/null)" = "egl|egl" ] || { echo "FAIL: without libOSMesa, --gl auto did not use EGL"; cat auto.log; fail=1; }
cmp -s osmesa/small.mp4 auto/small.mp4 || { echo "FAIL: the fallback's MP4 differs"; fail=1; }
LD_LIBRARY_PATH="$tmp/noosmesa" "$bin" run small.toml --t-end 0.03 --at 0.02 --gl osmesa --out forced --no-progress > forced.log 2>&1
st=$?
[ $st -eq 1 ] && grep -q "cannot load libOSMesa" forced.log || { echo "FAIL: --gl osmesa without libOSMesa: exit $st"; cat forced.log; fail=1; }
[ $fail -eq 0 ] && echo "OK: osmesa and egl give the same bytes; auto falls back to EGL without libOSMesa"
exit $fail
