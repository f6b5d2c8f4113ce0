#!/usr/bin/env python3
"""Rerun every exact row of docs/bad-input.md against a binary.

A row is checked when its first cell is a `vibroimpact ...` command in backticks, followed by an
exit code and the exact stderr (tables "command | exit | stderr"), or followed by the stderr
alone (the figure-command table "input | stderr", exit 2). The commands run in a fresh
directory holding the files of the table "Input files used above". stderr is compared as the
doc writes it: clap's `Usage:` / `For more information` lines left out, the remaining lines
joined by a space. Prints each mismatch; exit 1 if any. With `--update` the mismatching rows'
exit code and stderr are rewritten in the document with the binary's (review each printed
mismatch first: a changed message is a change of behaviour).

    python3 validation/regress/bad_input_rows.py target/release/vibroimpact [docs/bad-input.md] [--update]
"""
import os, re, shlex, subprocess, sys, tempfile

def cells(line):
    # Split a markdown row at `|` outside backtick spans.
    out, cur, tick = [], "", False
    i = 0
    while i < len(line):
        c = line[i]
        if c == "`":
            tick = not tick
        if c == "|" and not tick:
            out.append(cur.strip()); cur = ""
        else:
            cur += c
        i += 1
    out.append(cur.strip())
    return out[1:-1]

def code(cell):
    # `` x `` or `x` -> x (a `\|` in a table cell is a `|`)
    m = re.fullmatch(r"``\s?(.*?)\s?``", cell) or re.fullmatch(r"`(.*)`", cell)
    return m.group(1) if m else None

def main():
    update = "--update" in sys.argv
    argv = [a for a in sys.argv if a != "--update"]
    binary = os.path.abspath(argv[1])
    doc = argv[2] if len(argv) > 2 else "docs/bad-input.md"
    lines = open(doc, encoding="utf-8").read().splitlines()
    files, rows = {}, []
    for li, ln in enumerate(lines):
        if not ln.startswith("| "):
            continue
        c = cells(ln)
        if len(c) == 2 and code(c[0]) and c[0].startswith("`") and not c[0].startswith("``"):
            name = code(c[0])
            body = code(c[1])
            if name and body is not None and re.fullmatch(r"[\w.-]+\.json", name):
                files[name] = body
                continue
        cmd = code(c[0]) if c else None
        cmd = cmd.replace("\\|", "|") if cmd else None
        if not cmd or not (cmd.startswith("vibroimpact ") or cmd.startswith("(sleep")):
            continue
        if len(c) == 3 and c[1].isdigit():
            rows.append((cmd, int(c[1]), code(c[2]), li))
        elif len(c) == 2:
            rows.append((cmd, 2, code(c[1]), li))
    bad = 0
    with tempfile.TemporaryDirectory() as d:
        for name, body in files.items():
            with open(os.path.join(d, name), "w") as f:
                f.write(body)
        # The merge rows read a diagram document.
        subprocess.run([binary, "diagram", "--from", "6", "--to", "7", "--steps", "3",
                        "--out", "d.json"], cwd=d, capture_output=True, check=True)
        files["d.json"] = None
        for cmd, want_code, want_err, li in rows:
            if "|" in cmd or cmd.startswith("("):
                full = cmd.replace("vibroimpact", shlex.quote(binary), 1)
                p = subprocess.run(["bash", "-o", "pipefail", "-c", full], cwd=d,
                                   capture_output=True, text=True, timeout=600)
            else:
                args = shlex.split(cmd)[1:]
                p = subprocess.run([binary] + args, cwd=d, capture_output=True, text=True,
                                   timeout=600)
            err = " ".join(l.strip() for l in p.stderr.splitlines()
                           if l.strip() and not l.startswith("Usage:")
                           and not l.startswith("For more information"))
            got_code = p.returncode
            # The table of input files shows multi-line files joined on one line: serde's
            # line and column of those are not compared.
            if want_err and re.search(r"at line [2-9]\d* column \d+$", want_err):
                strip = lambda t: re.sub(r" at line \d+ column \d+$", "", t)
                want_err, err = strip(want_err), strip(err)
            if got_code != want_code or (want_err is not None and err != want_err):
                bad += 1
                print(f"MISMATCH {cmd}\n  doc:    {want_code} {want_err}\n  binary: {got_code} {err}")
                if update:
                    c = cells(lines[li])
                    esc = err.replace("|", "\\|")
                    shown = f"`` {esc} ``" if err else "(none)"
                    if len(c) == 3:
                        c[1], c[2] = str(got_code), shown
                    else:
                        c[1] = shown
                    lines[li] = "| " + " | ".join(c) + " |"
            for leftover in os.listdir(d):
                if leftover not in files:
                    print(f"LEFT {leftover} after {cmd}")
                    bad += 1
                    os.remove(os.path.join(d, leftover))
    print(f"{len(rows)} rows, {len(files)} input files, {bad} mismatches")
    if update and bad:
        with open(doc, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")
        print(f"updated {bad} rows of {doc}")
        sys.exit(0)
    sys.exit(1 if bad else 0)

main()
