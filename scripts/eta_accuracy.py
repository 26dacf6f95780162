#!/usr/bin/env python3
"""How good a command's overall ETA is (docs/commands.md "Progress"): runs the command with stderr
piped (so it prints plain progress lines), stamps each line, and compares every overall ETA it printed
after the first 10 % of the wall time (and before the last 5 %) with the time that was really left.

Usage: scripts/eta_accuracy.py [--log FILE] -- millviz figures all --out DIR
Prints the ratios ETA / truth (first, median, worst) and exits 0; the command's own status is passed on.
"""
import re
import subprocess
import sys
import time

UNITS = {"h": 3600, "min": 60, "s": 1}


def seconds(text):
    """'1 h 04 min', '2 min 06 s', '9.6 s' -> seconds"""
    total, found = 0.0, False
    for value, unit in re.findall(r"([0-9.]+)\s*(h|min|s)\b", text):
        total += float(value) * UNITS[unit]
        found = True
    return total if found else None


def main():
    args = sys.argv[1:]
    log = None
    if args[:1] == ["--log"]:
        log, args = args[1], args[2:]
    if args[:1] == ["--"]:
        args = args[1:]
    t0 = time.monotonic()
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, bufsize=1)
    stamped = []
    for line in p.stderr:
        stamped.append((time.monotonic() - t0, line.rstrip("\n")))
    p.wait()
    total = time.monotonic() - t0
    if log:
        with open(log, "w") as f:
            for t, l in stamped:
                f.write("%8.1f  %s\n" % (t, l))
    ratios = []
    for t, l in stamped:
        m = re.search(r"all: ([^;]*)$", l) or re.search(r"ETA ([^;]*)$", l) if "done" in l or "all:" in l else None
        if not m or t < 0.1 * total or total - t < 0.05 * total:  # the last 5 %: seconds, not a ratio, matter
            continue
        eta = seconds(m.group(1))
        if eta is not None:
            ratios.append((t, eta / (total - t)))
    print("%s: %.1f s; %d overall ETAs between 10 %% and 95 %% of it" % (" ".join(args), total, len(ratios)))
    if ratios:
        r = sorted(x for _, x in ratios)
        worst = max(r, key=lambda x: max(x, 1 / x) if x > 0 else float("inf"))
        print("ETA / truth: first %.2f (at %.0f s), median %.2f, range %.2f to %.2f, worst %.2f" % (
            ratios[0][1], ratios[0][0], r[len(r) // 2], r[0], r[-1], worst))
    sys.exit(p.returncode)


if __name__ == "__main__":
    main()
