#!/usr/bin/env python3
"""Checks that each folder includes only what ARCHITECTURE.md allows (the dependency direction).

Usage: check_architecture.py <source root>. Exit 1 and one line per violation otherwise."""
import pathlib
import re
import sys

# folder -> folders whose headers it may include (ARCHITECTURE.md, "Folders and what they may include")
ALLOWED = {
    "util": set(),
    "scenes": {"util"},
    "sim": {"scenes", "util"},
    "output": {"sim", "scenes", "util"},
    "validation": {"output", "sim", "scenes", "util"},
    "render": {"util"},
    "figures": {"validation", "output", "render", "scenes", "util", "sim"},
    "runs": {"figures", "validation", "render", "output", "sim", "scenes", "util"},
    "app": {"runs", "figures", "validation", "render", "output", "sim", "scenes", "util"},
    "python": {"runs", "figures", "validation", "render", "output", "sim", "scenes", "util"},
    "bench": {"render", "output", "sim", "scenes", "util"},
}
# figures/ reads runs through output/ and may take from sim/ only these include-light headers
FIGURES_SIM_HEADERS = {"jmak.h", "initial_state.h", "vec3.h"}
FIGURES_OUTPUT_HEADERS = {"run_folder.h"}


def main(root: pathlib.Path) -> int:
    owner = {}
    for folder in ALLOWED:
        for h in (root / folder).glob("*.h"):
            owner[h.name] = folder
    bad = []
    for folder, allowed in ALLOWED.items():
        for src in sorted((root / folder).glob("*.[ch]*")):
            for n, line in enumerate(src.read_text().splitlines(), 1):
                m = re.match(r'\s*#\s*include\s+"([^"]+)"', line)
                if not m:
                    continue
                inc = pathlib.PurePath(m.group(1)).name
                dep = owner.get(inc)
                if dep is None or dep == folder:
                    continue  # generated or own header
                where = f"{src.relative_to(root)}:{n}: includes {inc} ({dep}/)"
                if dep not in allowed:
                    bad.append(f"{where}: {folder}/ may include only {sorted(allowed) or 'nothing of millviz'}")
                elif folder == "figures" and dep == "sim" and inc not in FIGURES_SIM_HEADERS:
                    bad.append(f"{where}: figures/ may take from sim/ only {sorted(FIGURES_SIM_HEADERS)}")
                elif folder == "figures" and dep == "output" and inc not in FIGURES_OUTPUT_HEADERS:
                    bad.append(f"{where}: figures/ reads runs only through {sorted(FIGURES_OUTPUT_HEADERS)}")
    for b in bad:
        print(b)
    print(f"{len(bad)} include(s) against ARCHITECTURE.md")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1])))
