#!/bin/sh
# configure.sh <build folder> <cmake arguments...>: cmake's configure step with the Ninja generator, for
# the sanitized suite's unity build and the fuzz harnesses'. Ninja compiles every translation unit as
# soon as its own inputs exist, where make first waits for each library's dependencies to be linked: with
# a few large unity sources per library, make left a core idle for much of the sanitized build (305 s
# against 245 s on 2 cores; docs/testing.md "Time of the whole suite"). The Release build of the set-up,
# many small sources per library, took the same time with either (194 s), so it keeps cmake's default.
# A folder configured before with another generator is configured anew: its cache and CMakeFiles are
# removed (the next build then compiles everything).
set -eu
build=$1; shift
if [ -f "$build/CMakeCache.txt" ] && ! grep -qx 'CMAKE_GENERATOR:INTERNAL=Ninja' "$build/CMakeCache.txt"; then
  rm -rf "$build/CMakeCache.txt" "$build/CMakeFiles"
fi
exec cmake -B "$build" -G Ninja "$@"
