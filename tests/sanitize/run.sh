#!/bin/sh
# Builds millviz and its tests with AddressSanitizer and UndefinedBehaviorSanitizer (GCC) in their own
# build folder and runs the whole suite there, except this test itself and the fuzz label (its harnesses
# are already built with both sanitizers). Any ASan, LeakSanitizer or UBSan report fails the test: UBSan
# halts on the first error, ASan aborts. Leaks inside Mesa's OSMesa/llvmpipe and LLVM (allocated once
# per process by the GL driver, outside millviz) are suppressed by name in lsan.supp.
# Usage: run.sh <source folder> <build folder>
set -eu
src=$1; build=$2
here=$(cd "$(dirname "$0")" && pwd)
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMILLVIZ_SANITIZE=ON > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" > "$build.build.log" 2>&1 || { tail -30 "$build.build.log"; exit 1; }
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" -LE 'sanitize|fuzz'
