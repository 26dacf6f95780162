#!/usr/bin/env python3
"""Writes README.md's claims table from the rows millviz wrote (claims.json of an ensemble, of `figures
--seeds` or of `figures`; validation/claims.h), between the markers <!-- claims:begin --> and
<!-- claims:end -->, so that README's verdicts are the ones the code gave. Several files (one per reading)
are merged by reading; the first file's order of claims is kept.

Usage: scripts/readme_claims.py <claims.json> [<claims.json> ...] [--readme README.md]"""
import json
import os
import sys


def cell(row):
    """The primary definition's measurement and verdict, then each alternative whose verdict differs."""
    prim = [v for v in row["values"] if v["primary"]]
    alts = [v for v in row["values"] if not v["primary"]]
    if not prim:
        return "–"
    p = prim[0]
    s = f"{p['text']}: **{p['verdict']}**"
    pv = p["verdict"].split(" ")[0]
    flips = [v for v in alts if v["verdict"].split(" ")[0] != pv]
    for v in flips:
        s += f"; {v['definition']}: {v['text']}, {v['verdict']}"
    return s.replace("|", "/")


def table(rows):
    readings, ids, by = [], [], {}
    for r in rows:
        if r["reading"] not in readings:
            readings.append(r["reading"])
        if r["id"] not in ids:
            ids.append(r["id"])
        by[(r["id"], r["reading"])] = r
    out = ["| claim | primary definition | " + " | ".join(f"{rd} reading" for rd in readings) + " |",
           "|---|---|" + "---|" * len(readings)]
    for i in ids:
        first = next(by[(i, rd)] for rd in readings if (i, rd) in by)
        prim = next((v["definition"] for v in first["values"] if v["primary"]), "")
        cells = [cell(by[(i, rd)]) if (i, rd) in by else "–" for rd in readings]
        out.append(f"| {first['claim']} | {prim} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main():
    args = sys.argv[1:]
    readme = "README.md"
    if "--readme" in args:
        k = args.index("--readme")
        readme = args[k + 1]
        del args[k:k + 2]
    if not args:
        sys.exit(__doc__)
    rows = []
    for a in args:
        rows += json.load(open(a, encoding="utf-8"))
    t = table(rows)
    text = open(readme, encoding="utf-8").read()
    b, e = "<!-- claims:begin -->", "<!-- claims:end -->"
    if text.count(b) != 1 or text.count(e) != 1 or text.index(b) > text.index(e):
        sys.exit(f"{readme}: needs exactly one {b} before one {e}")
    head, rest = text.split(b)
    _, tail = rest.split(e)
    tmp = readme + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(head + b + "\n" + t + "\n" + e + tail)
    os.replace(tmp, readme)  # atomic: README is never half-written
    print(f"{readme}: claims table from {', '.join(args)} ({t.count(chr(10)) - 1} claims)")


if __name__ == "__main__":
    main()
