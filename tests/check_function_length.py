#!/usr/bin/env python3
"""Checks that no function of millviz outside tests/ is longer than LIMIT lines (signature to closing
brace), and prints the longest ones.

A function is a brace block opened, outside any other function, by a statement that ends in a
parameter list (with an optional const/noexcept/override/trailing return or a constructor's initialiser
list) and is not a control statement, a namespace, class, struct, enum or union. Comments, string and
character literals are blanked first, so their braces do not count. Lambdas count toward the function
that holds them.

Usage: check_function_length.py <source root> [LIMIT=60] [--top N]. Exit 1 and one line per function over
the limit otherwise."""
import pathlib
import re
import sys

FOLDERS = ["util", "scenes", "sim", "output", "validation", "render", "figures", "runs", "app", "python", "bench"]
NOT_FUNCTION = re.compile(r"^\s*(if|for|while|switch|catch|do|else|try|namespace|struct|class|enum|union|extern)\b")


def blank(text: str) -> str:
    """Comments, strings and character literals replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = ")" + (m.group(1) if m else "") + '"'
            j = text.find(end, i)
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(" " * (min(j, n - 1) - i + 1))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def no_preprocessor(text: str) -> str:
    """Preprocessor lines (with their continuations) replaced by empty lines."""
    out, cont = [], False
    for ln in text.split("\n"):
        pre = cont or ln.lstrip().startswith("#")
        cont = pre and ln.endswith("\\")
        out.append("" if pre else ln)
    return "\n".join(out)


def functions(path: pathlib.Path):
    """(name, first line, last line) of each function in the file."""
    text = no_preprocessor(blank(path.read_text()))
    found, stack = [], []  # stack entries: ("function", name, line) or ("other",)
    stmt_start, stmt = None, ""
    line = 1
    for c in text:
        if c == "\n":
            line += 1
        if c == "{":
            in_function = any(e[0] == "function" for e in stack)
            head = stmt.strip()
            is_function = (not in_function and ")" in head and not NOT_FUNCTION.match(head)
                           and not head.endswith("=") and "(" in head)
            if is_function:
                name = re.findall(r"([~\w:<>]+)\s*\(", head)
                stack.append(("function", name[0] if name else "?", stmt_start or line))
            else:
                stack.append(("other",))
            stmt, stmt_start = "", None
        elif c == "}":
            if stack:
                e = stack.pop()
                if e[0] == "function":
                    found.append((e[1], e[2], line))
            stmt, stmt_start = "", None
        elif c == ";":
            stmt, stmt_start = "", None
        else:
            if stmt_start is None and not c.isspace():
                stmt_start = line
            stmt += c
    return found


def main(argv) -> int:
    root = pathlib.Path(argv[1])
    limit = int(argv[2]) if len(argv) > 2 and argv[2].isdigit() else 60
    top = int(argv[argv.index("--top") + 1]) if "--top" in argv else 5
    rows = []
    for folder in FOLDERS:
        for src in sorted((root / folder).glob("*.[ch]*")):
            if src.suffix not in (".cpp", ".h"):
                continue
            for name, a, b in functions(src):
                rows.append((b - a + 1, f"{src.relative_to(root)}:{a}", name))
    rows.sort(reverse=True)
    over = [r for r in rows if r[0] > limit]
    for n, where, name in over:
        print(f"{where}: {name} is {n} lines (at most {limit} outside tests/)")
    print(f"{len(rows)} functions; the longest:")
    for n, where, name in rows[:top]:
        print(f"  {n:4d} {where} {name}")
    print(f"{len(over)} function(s) over {limit} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
