#!/usr/bin/env python3
"""Copies the claims table of an ensemble.md or validate.md written by millviz into README.md, between the
markers <!-- claims:begin --> and <!-- claims:end -->, so that README's verdicts are the ones the code
printed. Usage: scripts/readme_claims.py <ensemble.md or validate.md> [README.md]"""
import sys


def claims_table(text):
    lines = text.splitlines()
    start = next((i for i, l in enumerate(lines) if l.startswith("| claim |")), None)
    if start is None:
        sys.exit(f"{sys.argv[1]}: no claims table (a line starting with '| claim |')")
    end = start
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return "\n".join(lines[start:end])


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    src, readme = sys.argv[1], sys.argv[2] if len(sys.argv) == 3 else "README.md"
    table = claims_table(open(src, encoding="utf-8").read())
    text = open(readme, encoding="utf-8").read()
    b, e = "<!-- claims:begin -->", "<!-- claims:end -->"
    if text.count(b) != 1 or text.count(e) != 1 or text.index(b) > text.index(e):
        sys.exit(f"{readme}: needs exactly one {b} before one {e}")
    head, rest = text.split(b)
    _, tail = rest.split(e)
    tmp = readme + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(head + b + "\n" + table + "\n" + e + tail)
    import os
    os.replace(tmp, readme)  # atomic: README is never half-written
    print(f"{readme}: claims table from {src} ({table.count(chr(10)) - 1} claims)")


if __name__ == "__main__":
    main()
