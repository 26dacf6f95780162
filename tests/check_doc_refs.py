#!/usr/bin/env python3
"""Every documentation page a source file cites exists, with the heading it names: citations of the form
docs/<page>.md or docs/<page>.md "Heading" in the project's tracked files (a citation may run over a
comment line break), and no citation of a README section (README.md is the first page only; the rest is
in docs/). Usage: check_doc_refs.py <source root>. Exit 1 and one line per broken citation."""
import pathlib
import re
import subprocess
import sys


def headings(page):
    out = set()
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.startswith("#") and not line.startswith("#!"):
            out.add(line.lstrip("#").strip())
    return out


def main(root):
    files = subprocess.check_output(["git", "-C", str(root), "ls-files"], text=True).split()
    bad, n = [], 0
    for f in files:
        p = root / f
        if not p.is_file() or p.suffix in (".png", ".pdf", ".mp4", ".traj") or "corpus" in f or f == "tests/check_doc_refs.py":
            continue
        try:
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        flat = re.sub(r'\n\s*(//|#)\s*', " ", text)  # comment continuation lines joined
        flat = flat.replace('\\"', '"')
        for m in re.finditer(r'README "([^"]+)"', flat):
            bad.append(f'{f}: cites README "{m.group(1)}"; README.md is the first page, the sections are in docs/')
        for m in re.finditer(r'docs/([a-z_]+)\.md(?:\s+"([^"]+)")?', flat):
            n += 1
            page = root / "docs" / (m.group(1) + ".md")
            if not page.is_file():
                bad.append(f"{f}: cites docs/{m.group(1)}.md, which does not exist")
            elif m.group(2) and re.sub(r"\s+", " ", m.group(2)) not in headings(page):
                bad.append(f'{f}: cites docs/{m.group(1)}.md "{m.group(2)}", which has no such heading')
    for b in bad:
        print(b)
    print(f"{n} citations of docs pages checked, {len(bad)} broken")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1])))
