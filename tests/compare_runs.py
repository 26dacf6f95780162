#!/usr/bin/env python3
"""Compares two output trees file by file (a killed-and-resumed run or ensemble against an uninterrupted
one): the same set of files, every file byte-identical, except manifest.json, which is compared as JSON
with its timing and provenance fields removed (wall times, speeds, peak memory, where the trajectory came
from and how much of it this run simulated). Exit 1 naming every difference.

Usage: compare_runs.py <folder A> <folder B> [--skip NAME ...]   (NAME: a file name skipped everywhere)"""
import json
import os
import sys

# manifest fields that depend on how a run was executed, not on what it computed
TIMING = {"wall_time_s", "dem_wall_time_s", "particle_steps_per_s", "replay_ms", "peak_memory_bytes", "source", "file",
          "steps_simulated_by_this_run", "steps_recorded", "proximity_intervals", "threads_before_log", "scene_source"}


def diff_keys(a, b, path=""):
    """The dotted keys whose values differ between two stripped manifests."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += diff_keys(a.get(k), b.get(k), path + k + ".")
        return out
    return [] if a == b else [path.rstrip(".")]


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in TIMING}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def files(root, skip):
    out = set()
    for d, _, fs in os.walk(root):
        for f in fs:
            if f not in skip and not f.endswith(".tmp"):
                out.add(os.path.relpath(os.path.join(d, f), root))
    return out


def main():
    args = sys.argv[1:]
    skip = set()
    while "--skip" in args:
        k = args.index("--skip")
        skip.add(args[k + 1])
        del args[k:k + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    a, b = args
    fa, fb = files(a, skip), files(b, skip)
    bad = [f"only in {a}: {f}" for f in sorted(fa - fb)] + [f"only in {b}: {f}" for f in sorted(fb - fa)]
    for f in sorted(fa & fb):
        pa, pb = os.path.join(a, f), os.path.join(b, f)
        if os.path.basename(f) == "manifest.json":
            ma, mb = strip(json.load(open(pa))), strip(json.load(open(pb)))
            if ma != mb:
                bad.append(f"{f}: manifests differ beyond timing and provenance in {', '.join(diff_keys(ma, mb))}")
        elif open(pa, "rb").read() != open(pb, "rb").read():
            bad.append(f"{f}: differs")
    for x in bad:
        print("FAIL: " + x)
    if not fa:
        print(f"FAIL: {a} holds no file")
        return 1
    print(f"compared {len(fa & fb)} files: {'identical' if not bad else str(len(bad)) + ' difference(s)'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
