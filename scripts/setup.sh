#!/bin/sh
# Set-up used by both README commands: install the Debian packages, configure and build (Release).
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
# The Python module (docs/python.md): build/python on the path of the system python3 (Debian's, with
# python3-numpy and python3-pandas) and of the python3 first on PATH if that is another one, through a
# millviz.pth file in each one's site-packages; `python3 -c "import millviz"` then works.
for py in /usr/bin/python3 "$(command -v python3)"; do
  [ -x "$py" ] || continue
  site=$("$py" -c 'import site; print(site.getsitepackages()[0])') || continue  # e.g. a venv without it
  mkdir -p "$site" && printf '%s\n' "$(pwd)/build/python" > "$site/millviz.pth" || echo "setup: could not write $site/millviz.pth" >&2
done
