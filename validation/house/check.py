#!/usr/bin/env python3
"""The house rules of the repository, checked (CI step 1b, `.ci/run`):

- no Rust file (src/, tests/, benches/) over 800 lines;
- no Rust function over 150 lines (from its `fn` line to its closing brace);
- no import of `crate::scene` below the scene (only src/scene/, src/cli/, src/main.rs and
  src/lib.rs may name it), and no scene file that drives time itself (`crate::integrate`);
- no issue number in src/ or tests/ (file names, identifiers, comments): docs/history.md says
  what the numbers in docs/ mean;
- the repository cites no file outside itself (the two design notes that guided its start).

Usage: python3 validation/house/check.py [--list]  (exit 1 and one line per breach; `--list`
also prints the largest files and functions).
"""
import os
import re
import subprocess
import sys

MAX_FILE_LINES = 800
MAX_FN_LINES = 150
ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def tracked(*dirs):
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", *dirs],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    return sorted(f for f in out if os.path.isfile(os.path.join(ROOT, f)))


def code_only(text):
    """`text` with comments, string and char literals blanked (newlines kept), so that braces
    and words in them do not count."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif re.match(r'b?r#*"', text[i:i + 40]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'b?r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            j += 1
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            if m:  # a char literal; otherwise a lifetime
                out.append(" " * m.end())
                i += m.end()
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


FN = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:(?:const|async|unsafe|extern\s+\"C\")\s+)*fn\s+(\w+)", re.M)


def functions(path):
    """(name, first line, line count) of every fn with a body in the Rust file `path`."""
    text = code_only(open(path, encoding="utf-8").read())
    found = []
    for m in FN.finditer(text):
        i = m.end()
        depth = 0
        # the body starts at the first `{` at bracket depth 0 (skipping the signature's
        # generics, arguments and where clause); a `;` first means a declaration only
        while i < len(text):
            ch = text[i]
            if ch in "([<" and False:
                pass
            if ch == ";" and depth == 0:
                i = -1
                break
            if ch == "(":
                depth += 1
            elif ch == ")":
                depth -= 1
            elif ch == "{" and depth == 0:
                break
            i += 1
        if i < 0 or i >= len(text):
            continue
        braces, j = 0, i
        while j < len(text):
            if text[j] == "{":
                braces += 1
            elif text[j] == "}":
                braces -= 1
                if braces == 0:
                    break
            j += 1
        first = text.count("\n", 0, m.start()) + 1
        last = text.count("\n", 0, j) + 1
        found.append((m.group(1), first, last - first + 1))
    return found


def main():
    listing = "--list" in sys.argv
    breaches = []
    rust = [f for f in tracked("src", "tests", "benches") if f.endswith(".rs")]
    sizes, fns = [], []
    for f in rust:
        path = os.path.join(ROOT, f)
        lines = open(path, encoding="utf-8").read().count("\n")
        sizes.append((lines, f))
        if lines > MAX_FILE_LINES:
            breaches.append(f"{f}: {lines} lines (at most {MAX_FILE_LINES})")
        for name, first, count in functions(path):
            fns.append((count, f"{f}:{first} {name}"))
            if count > MAX_FN_LINES:
                breaches.append(f"{f}:{first}: fn {name} is {count} lines (at most {MAX_FN_LINES})")
    for f in rust:
        if not f.startswith("src/"):
            continue
        raw = open(os.path.join(ROOT, f), encoding="utf-8").read()
        text = code_only(raw)
        upper = f.startswith(("src/scene/", "src/cli/")) or f in ("src/main.rs", "src/lib.rs")
        # In code or in a doc comment (an intra-doc link is a reference upward too).
        if not upper and re.search(r"\bcrate::scene\b|\bsuper::scene\b", raw):
            breaches.append(f"{f}: imports crate::scene from below the scene")
        if f.startswith("src/scene/") and re.search(r"\bcrate::integrate\b", text):
            breaches.append(f"{f}: a scene file drives time itself (imports crate::integrate)")
    issue = re.compile(r"\bissues?[ _#-]*\d+|\bissue_\d+", re.I)
    for f in tracked("src", "tests"):
        if issue.search(f):
            breaches.append(f"{f}: an issue number in the file name")
        try:
            text = open(os.path.join(ROOT, f), encoding="utf-8").read()
        except UnicodeDecodeError:
            continue
        for k, line in enumerate(text.splitlines(), 1):
            if issue.search(line):
                breaches.append(f"{f}:{k}: an issue number: {line.strip()[:100]}")
    outside = re.compile(r"\b(DESIGN|STYLE)\.md\b|\.\./shared/")
    for f in tracked("."):
        if f == "validation/house/check.py":
            continue
        try:
            text = open(os.path.join(ROOT, f), encoding="utf-8").read()
        except (UnicodeDecodeError, IsADirectoryError):
            continue
        for k, line in enumerate(text.splitlines(), 1):
            if outside.search(line):
                breaches.append(f"{f}:{k}: cites a file outside the repository: {line.strip()[:100]}")
    if listing:
        print("largest files:", ", ".join(f"{f} {n}" for n, f in sorted(sizes)[-5:][::-1]))
        print("longest functions:", ", ".join(f"{f} {n}" for n, f in sorted(fns)[-5:][::-1]))
    for b in breaches:
        print("HOUSE", b)
    print(f"house: {len(rust)} Rust files, {len(fns)} functions, {len(breaches)} breach(es)")
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main())
