#!/usr/bin/env python3
"""Writes docs/accuracy.md's table "Unit-test measurements" from the suite's own output: every line
"measured: <what> = <value>" that the unit tests print (tests/test_util.h report_measurement), between
the markers <!-- measured:begin --> and <!-- measured:end -->, so that the page's numbers are the suite's.

Usage: scripts/docs_measurements.py [<build folder, default build>] [--page docs/accuracy.md]
(runs `ctest --test-dir <build> -L unit -R 'Energy|Frames|Stiff' -V`)."""
import os
import re
import subprocess
import sys


def main():
    args = sys.argv[1:]
    page = "docs/accuracy.md"
    if "--page" in args:
        k = args.index("--page")
        page = args[k + 1]
        del args[k:k + 2]
    build = args[0] if args else "build"
    r = subprocess.run(["ctest", "--test-dir", build, "-L", "unit", "-R", "Energy|Frames|Stiff", "-V"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit("the unit tests failed; nothing written:\n" + r.stdout[-3000:])
    rows = []
    for line in r.stdout.splitlines():
        m = re.search(r"measured: (.*) = (.*)$", line)
        if m and (m.group(1), m.group(2)) not in rows:
            rows.append((m.group(1), m.group(2)))
    if not rows:
        sys.exit("no 'measured:' line in the tests' output; nothing written")
    table = "| measurement | value |\n|---|---|\n" + "\n".join(f"| {a} | {b} |" for a, b in rows)
    text = open(page, encoding="utf-8").read()
    b, e = "<!-- measured:begin -->", "<!-- measured:end -->"
    if text.count(b) != 1 or text.count(e) != 1:
        sys.exit(f"{page}: needs one {b} and one {e}")
    head, rest = text.split(b)
    _, tail = rest.split(e)
    with open(page + ".tmp", "w", encoding="utf-8") as f:
        f.write(head + b + "\n" + table + "\n" + e + tail)
    os.replace(page + ".tmp", page)
    print(f"{page}: {len(rows)} measurements from the unit tests")


if __name__ == "__main__":
    main()
