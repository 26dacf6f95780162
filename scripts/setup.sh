#!/bin/sh
# Set-up used by both README commands: install the Debian packages, configure and build (Release).
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
