#!/bin/sh
# Builds millviz and its tests with AddressSanitizer and UndefinedBehaviorSanitizer (GCC) in their own
# build folder and runs the suite there, except this test itself, the fuzz label (its harnesses are
# already built with both sanitizers) and the four long tests listed below. Any ASan, LeakSanitizer or UBSan report fails the test: UBSan
# halts on the first error, ASan aborts. Leaks inside Mesa's OSMesa/llvmpipe and LLVM (allocated once
# per process by the GL driver, outside millviz) are suppressed by name in lsan.supp.
#
# What it leaves out, to keep CI short, each because shorter tests run the same millviz code under both
# sanitizers (the tests themselves still run in the normal build); what only the left-out test covers
# is named after "only":
#   NoEscape.*                       the engine at 40 Hz for a long trajectory (stiff_suite's nu40 case;
#                                    only: the literal reading at 40 Hz, a pile started on the base)
#   Determinism.OneAndTwoThreads*    the engine on 1 and 2 threads (cli_determinism runs both, design
#                                    reading; only: the literal reading's constants)
#   Replay.IdenticalToOnline*        the replay against the online reaction (Replay.EndStep*,
#                                    Image.FigureChecksumsOnASmallRun and every CLI run with the reaction
#                                    on replay; only: check_interval_steps > 1)
#   Proximity.SameIntervals*         the proximity log against a brute-force search (every CLI run with
#                                    the reaction on writes the log, `millviz run` on its own thread;
#                                    only: skins other than the default, a 4-deep queue)
#   stiff_suite                      about 30 long CLI runs of extreme parameters (477 s under the
#                                    sanitizers, the longest test there): the same engine, step loop and
#                                    writers as the short CLI tests; its refusal (exit 3) is in
#                                    cli_bad_input, and its non-finite stop (exit 4, with the checkpoint)
#                                    moved there as a 0.02 s run; only: the extreme parameters' branches
#                                    (containment beyond 2 d, 40 Hz, k = 1e-3 and 1e5)
#   cli_resume                       a run killed and resumed (357 s): Replay.SaveLoadExtend* and
#                                    cli_ensemble's kill-and-resume cover saving and resuming a trajectory;
#                                    only: `run --no-cache`'s checkpoint in the output folder
#   cli_determinism                  1 and 2 threads, every output (301 s): Determinism.ThreadCount* runs
#                                    the engine on 2 threads, the image tests the PNG and MP4 writers;
#                                    only: whole-run outputs compared across thread counts
#   cli_cluster                      the one-node Slurm cluster (258 s): cli_ensemble runs plan, task and
#                                    collect; only: submit_sbatch's pipe, fork and exec of sbatch
#   python_module                    not built here: an ASan-instrumented extension needs ASan preloaded
#                                    into Python. The C++ it calls (the readers, run_scene, replay_run)
#                                    runs under both sanitizers in the CLI tests and Replay.*; only: the
#                                    pybind11 glue (python/millviz_module.cpp)
# The build is at -O1 (what ASan's documentation advises for usable speed; a quarter less compile time than
# -O2 for about as long a test run: 331 against 447 core-seconds, 259 against 251 s of tests), has line
# tables only (-g1: file and line in every report, half the compile time of -g), is a
# unity build (8 sources per translation unit: the heavy headers, nlohmann/json and toml++ above all, are
# parsed and their templates compiled once per batch rather than once per file; render/ is left out of
# it) and has only the targets the tests run (no benchmarks, no Python module). Timeouts are scaled for the sanitizers' slowdown in
# tests/CMakeLists.txt (MILLVIZ_TIMEOUT_SCALE).
# Usage: run.sh <source folder> <build folder>
set -eu
src=$1; build=$2
here=$(cd "$(dirname "$0")" && pwd)
sh "$src/scripts/configure.sh" "$build" -S "$src" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DMILLVIZ_SANITIZE=ON > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target millviz millviz_unit_tests millviz_image_tests millviz_report_fixture > "$build.build.log" 2>&1 || { tail -30 "$build.build.log"; exit 1; }
# intercept_tls_get_addr=0: GCC 12's sanitizer runtime (DTLS_on_tls_get_addr, sanitizer_tls_get_addr.cpp)
# takes a dynamic TLS block whose start lies 16 bytes past a page boundary for one with a glibc 2.19
# header and reads its range from the two words before it; since glibc 2.25 there is no such header, so
# a block that lands there by chance gives a garbage range, and LeakSanitizer's tracer dies scanning it
# at exit ("Tracer caught signal 11" after "DTLS ... at 0x1409-..."; google/sanitizers#1322). Seen in 8
# of 18 runs of egl.Image.FigureChecksumsOnASmallRun beside another test (millviz loads its GL library,
# OSMesa or EGL, by dlopen, and EGL's libraries have dynamic TLS), in none of 16 with this flag. It is set
# for every process of the suite. Without the interceptor the dynamic TLS of dlopen'd libraries is not
# scanned as a root (millviz's own thread_locals are in static TLS, still scanned; ASan's memory-error
# checks do not use it): that can only add leak reports, never hide one; a new one reachable only from
# Mesa's or glvnd's thread-locals would need a suppression in lsan.supp, not a fix in millviz.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:intercept_tls_get_addr=0"
export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" -LE 'sanitize|fuzz' \
  -E '^(NoEscape[.]|Determinism[.]OneAndTwoThreads|Replay[.]IdenticalToOnline|Proximity[.]SameIntervals|python_module$|stiff_suite$|cli_resume$|cli_determinism$|cli_cluster$)'
