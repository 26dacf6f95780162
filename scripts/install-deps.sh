#!/bin/sh
# Installs every Debian 12 package that millviz needs to build, test and benchmark.
# Idempotent: packages already present are left as they are. Run as root.
set -eu
PACKAGES="
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev libglm-dev libstb-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libosmesa6-dev libegl-dev libegl-mesa0
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev ffmpeg
  libcairo2-dev libpango1.0-dev fonts-dejavu-core
  libssl-dev
  python3 python3-vtk9 python3-numpy python3-websockets
  python3-dev pybind11-dev python3-pybind11 python3-pandas python3-pytest python3-nbclient python3-ipykernel python3-nbformat python3-matplotlib
  chromium poppler-utils
  clang libclang-rt-14-dev libomp-dev
  slurm-wlm munge
"
missing=""
for p in $PACKAGES; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  # shellcheck disable=SC2086
  apt-get install -y -qq --no-install-recommends $missing
fi
