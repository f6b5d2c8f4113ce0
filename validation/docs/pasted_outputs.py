#!/usr/bin/env python3
"""Rerun every pasted command output of README.md and docs/*.md against a binary.

    python3 validation/docs/pasted_outputs.py [BIN] [--update] [--all] [--timeout S] [FILE.md[:LINE] ...]

BIN defaults to target/release/vibroimpact; FILE.md (default: README.md and docs/*.md) limits the
check to those documents, FILE.md:LINE to the block whose opening fence is on line LINE (to
--update one reviewed block). Exit 1 if any pasted output differs from what the binary prints (a
unified diff per drift is printed) or a document breaks the convention below, 0 otherwise. The
rows of docs/bad-input.md are checked too, by validation/regress/bad_input_rows.py (called, with
--update passed on, whenever docs/bad-input.md is among the documents).

Convention (docs/README authors: this is the whole of it)

* A pasted output is a fenced code block whose first line starts with `$ `. Every `$ ` line is
  a command (a line ending in `\\` continues on the next line); the lines up to the next `$ `
  line are what it prints, stdout and stderr together as a terminal shows them (stdin is
  /dev/null, so no progress lines). Several commands may share a block: they run one after the
  other in the same directory, so a later one may read what an earlier one wrote.
* A command is a bash command line; `vibroimpact` is the binary under test. It runs in a fresh
  scratch directory holding a copy of the checkout (without .git and target), so
  `validation/paper/fig07b.json` is found and a written file (`--csv out.csv`) lands in the
  scratch directory and nowhere else. The scratch directory's path in an output is shown as
  `...` (e.g. `wrote .../out.csv`).
* The exit code must be 0, unless the command's last line ends with the comment `# exit N`
  (bash ignores it; the script checks the code is N).
* A line `...` (indentation allowed) stands for any number of output lines, none included.
* `<!-- file: NAME -->` on the line before a fenced block makes the block's text the file NAME
  in the scratch directory of every command of the same document (a scene shown in the doc and
  then run by name).
* `<!-- unchecked: REASON -->` on the line before a fenced block: the block is not rerun (REASON
  says why: it needs a cluster, takes minutes, shows another machine's failure, ...). Such blocks
  are counted and listed. With --all, the unchecked blocks that have `$ ` commands are run too.
* A fenced block with no language tag (a bare fence) is taken to be an output: it must start
  with `$ ` or carry `<!-- unchecked: ... -->`; a bare block that is neither is an error. A
  block that is no output at all (a diagram, a formula, a list) takes a tag such as `text`.

Masks: a pasted line and a printed line are compared after the substitutions of MASKS below
(applied to both); trailing blanks of a line, and blank lines at the end of an output, are
dropped from what the binary printed (markdown keeps them invisible).

--update rewrites every drifting block with what the binary printed (review the diff first: a
changed number is a change of behaviour). It keeps the block's `...` elisions (the head and tail
lines around them are refilled, a middle part is kept where the output still contains it) and,
line for line, the pasted text wherever it already equals the output under the masks (so a
wall-clock time is not rewritten on every update); a changed exit code is written as `# exit N`.
"""
import difflib
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# (pattern, replacement, why). Each is applied, in order, to the pasted and to the printed line
# before they are compared. Keep this list short: a mask hides a change.
MASKS = [
    # The only outputs of the binary that differ between two runs of the same command are the
    # wall-clock times of the batch tasks (src/scene/map.rs, diagram.rs, calibrate.rs): they vary
    # with the machine and its load; the counts and results around them do not. The same four
    # as validation/regress/run.sh masks.
    (r"\b\d+(\.\d+)? s \(\d+(\.\d+)? ms per cell\)", "T s (T ms per cell)",
     "map: `followed: 44.97 s (111.6 ms per cell)`"),
    (r"\b\d+(\.\d+)? s \(\d+ iterates/s\)", "T s (N iterates/s)",
     "diagram: `... iterates each: 0.42 s (41000 iterates/s)`"),
    (r"candidates in \d+(\.\d+)? s", "candidates in T s", "calibrate: `276 candidates in 54.1 s`"),
    (r'"seconds": ?[0-9.eE+-]+', '"seconds":T', "calibrate --json: `\"seconds\":54.1`"),
]

FENCE = re.compile(r"^(```+|~~~+)\s*([^`\s]*)")
MARK = re.compile(r"^<!--\s*(unchecked|file):\s*(.*?)\s*-->\s*$")
EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")


def mask(line):
    line = line.rstrip()
    for pat, rep, _ in MASKS:
        line = re.sub(pat, rep, line)
    return line


def is_elision(line):
    return line.strip() == "..."


class Block:
    def __init__(self, doc, start, end, info, lines, marks):
        self.doc, self.start, self.end = doc, start, end  # start: fence line index; end: closing
        self.info, self.lines, self.marks = info, lines, marks

    @property
    def where(self):
        return f"{os.path.relpath(self.doc, REPO)}:{self.start + 1}"


def parse(doc, text):
    """The fenced blocks of a document, with the marker comments right above each."""
    lines = text.split("\n")
    blocks, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence = m.group(1)
        j = i + 1
        while j < len(lines) and not lines[j].startswith(fence):
            j += 1
        marks, k = {}, i - 1
        while k >= 0 and MARK.match(lines[k]):
            mk = MARK.match(lines[k])
            marks[mk.group(1)] = mk.group(2)
            k -= 1
        blocks.append(Block(doc, i, j, m.group(2), lines[i + 1:j], marks))
        i = j + 1
    return blocks


def commands(block):
    """[(command text, first line index in block, last line index, [output line indices])]."""
    out, cur, i, L = [], None, 0, block.lines
    while i < len(L):
        if L[i].startswith("$ "):
            first = i
            cmd = [L[i][2:]]
            while cmd[-1].endswith("\\") and i + 1 < len(L):
                i += 1
                cmd.append(L[i])
            cur = ["\n".join(cmd), first, i, []]
            out.append(cur)
        elif cur is not None:
            cur[3].append(i)
        i += 1
    return out


def glob_match(pat, act):
    """pat: masked pasted lines, None for an elision; act: masked printed lines."""
    n, m = len(pat), len(act)
    ok = [[False] * (m + 1) for _ in range(n + 1)]
    ok[n][m] = True
    for i in range(n - 1, -1, -1):
        for j in range(m, -1, -1):
            if pat[i] is None:
                ok[i][j] = ok[i + 1][j] or (j < m and ok[i][j + 1])
            else:
                ok[i][j] = j < m and pat[i] == act[j] and ok[i + 1][j + 1]
    return ok[0][0]


def keep_equal(doc, act):
    """act, but the pasted line wherever the two agree under the masks."""
    sm = difflib.SequenceMatcher(None, [mask(x) for x in doc], [mask(x) for x in act], autojunk=False)
    new = []
    for op, a0, a1, b0, b1 in sm.get_opcodes():
        new.extend(doc[a0:a1] if op == "equal" else act[b0:b1])
    return new


def covered(seg, act):
    """How many leading lines of act the pasted lines seg stand for: up to the last line of seg
    found in act (in order, under the masks), plus the lines of seg after it."""
    sm = difflib.SequenceMatcher(None, [mask(x) for x in seg], [mask(x) for x in act], autojunk=False)
    hits = [m for m in sm.get_matching_blocks() if m.size]
    if not hits:
        return min(len(seg), len(act))
    last = hits[-1]
    return min(len(act), last.b + last.size + len(seg) - (last.a + last.size))


def rebuild(doc, act):
    """The pasted lines `doc` (with elisions) refilled from the printed lines `act`: the lines
    before the first elision from the start of act, those after the last from its end (each as
    far as its lines are found there), a middle part kept where act still contains it."""
    if not any(is_elision(x) for x in doc):
        return keep_equal(doc, act)
    segs, elis = [[]], []
    for x in doc:
        if is_elision(x):
            elis.append(x)
            segs.append([])
        else:
            segs[-1].append(x)
    head, tail = segs[0], segs[-1]
    n = covered(head, act)
    m = len(act) - covered(tail[::-1], act[n:][::-1])
    if m <= n:
        return keep_equal([x for x in doc if not is_elision(x)], act)
    new = keep_equal(head, act[:n])
    rest = act[n:m]
    pos = 0
    for e, seg in zip(elis[:-1], segs[1:-1]):
        ms = [mask(x) for x in seg]
        mr = [mask(x) for x in rest]
        hit = next((p for p in range(pos, len(rest) - len(seg) + 1) if mr[p:p + len(seg)] == ms), None)
        if hit is not None and seg:
            if hit > pos:
                new.append(e)
            new.extend(seg)
            pos = hit + len(seg)
    if pos < len(rest):
        new.append(elis[-1])
    new.extend(keep_equal(tail, act[m:]))
    return new


def checkout_copy(dst):
    """A copy of the checkout (.git and target left out): the template of every scratch dir."""
    shutil.copytree(REPO, dst, symlinks=True, ignore=lambda d, names: [
        n for n in names if d == REPO and n in (".git", "target")])


def run_block(block, files, bindir, template, timeout):
    """Run a block's commands; [(cmd, want_code, got_code, printed lines, ...)] and the seconds."""
    res, t0 = [], time.monotonic()
    with tempfile.TemporaryDirectory(prefix="vi-docs-") as scratch:
        subprocess.run(["cp", "-a", template + "/.", scratch], check=True)
        for name, body in files.items():
            p = os.path.join(scratch, name)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "w", encoding="utf-8") as f:
                f.write(body)
        env = dict(os.environ, PATH=bindir + os.pathsep + os.environ.get("PATH", ""), LC_ALL="C")
        for cmd, first, last, outs in commands(block):
            m = EXIT.search(block.lines[last])
            want = int(m.group(1)) if m else 0
            try:
                p = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=scratch, env=env,
                                   stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, timeout=timeout)
                text, code = p.stdout.decode("utf-8", "replace"), p.returncode
            except subprocess.TimeoutExpired as e:
                text = (e.output or b"").decode("utf-8", "replace") + f"[timed out after {timeout} s]\n"
                code = None
            real = os.path.realpath(scratch)
            text = text.replace(real, "...").replace(scratch, "...")
            got = [x.rstrip() for x in text.split("\n")]
            while got and got[-1] == "":
                got.pop()
            res.append((cmd, want, code, got, first, last, outs))
    return res, time.monotonic() - t0


def main():
    args = sys.argv[1:]
    update = "--update" in args
    run_all = "--all" in args
    timeout = 60.0
    if "--timeout" in args:
        k = args.index("--timeout")
        timeout = float(args[k + 1])
        del args[k:k + 2]
    args = [a for a in args if a not in ("--update", "--all")]
    is_doc = lambda a: re.search(r"\.md(:\d+)?$", a)
    binary = os.path.abspath(args[0]) if args and not is_doc(args[0]) else os.path.join(REPO, "target/release/vibroimpact")
    only = {}  # document -> the fence lines asked for (none: every block)
    for a in filter(is_doc, args):
        path, _, line = a.partition(":")
        only.setdefault(os.path.abspath(path), set()).update([int(line)] if line else [])
    docs = list(only)
    if not docs:
        docs = [os.path.join(REPO, "README.md")] + sorted(glob.glob(os.path.join(REPO, "docs", "*.md")))
    if not os.access(binary, os.X_OK):
        sys.exit(f"no executable binary at {binary} (cargo build --release)")
    t_start = time.monotonic()
    # clap prints the program's name in usage lines: the binary is run through a link named
    # vibroimpact, first on PATH.
    bindir = tempfile.mkdtemp(prefix="vi-bin-")
    os.symlink(binary, os.path.join(bindir, "vibroimpact"))
    template = os.path.join(bindir, "checkout")
    drifts, errors, counts, unchecked, slow, times = 0, [], {}, [], [], []
    try:
        checkout_copy(template)
        for doc in docs:
            text = open(doc, encoding="utf-8").read()
            blocks = parse(doc, text)
            files = {b.marks["file"]: "\n".join(b.lines) + "\n" for b in blocks if "file" in b.marks}
            rel = os.path.relpath(doc, REPO)
            c = counts.setdefault(rel, [0, 0])
            edits = []  # (block, new lines)
            for b in blocks:
                if only.get(doc) and b.start + 1 not in only[doc]:
                    continue
                has_cmd = bool(b.lines) and b.lines[0].startswith("$ ")
                if not has_cmd and "unchecked" not in b.marks and any(x.startswith("$ ") for x in b.lines):
                    errors.append(f"{b.where}: `$ ` lines, but not on the block's first line "
                                  "(the block is not checked)")
                if "unchecked" in b.marks:
                    if not b.marks["unchecked"]:
                        errors.append(f"{b.where}: `<!-- unchecked: -->` without a reason")
                    c[1] += 1
                    unchecked.append((b.where, b.marks["unchecked"]))
                    if not (run_all and has_cmd):
                        continue
                elif not has_cmd:
                    if b.info == "":
                        errors.append(f"{b.where}: a bare fenced block that is neither a `$ ` "
                                      "output nor marked `<!-- unchecked: REASON -->` (a block "
                                      "that is not an output takes a language tag, e.g. ```text)")
                    continue
                else:
                    c[0] += 1
                res, secs = run_block(b, files, bindir, template, timeout)
                times.append((secs, b.where))
                if secs > 20 and "unchecked" not in b.marks:
                    slow.append((b.where, secs))
                timed_out = [cmd for cmd, _, code, *_ in res if code is None]
                if timed_out:
                    errors.append(f"{b.where}: timed out after {timeout:.0f} s: {timed_out[0].splitlines()[0]} "
                                  "(mark the block unchecked, or shorten it)")
                    continue
                new_lines, bad = list(b.lines), False
                # rebuild from the bottom so that the indices above stay valid
                for cmd, want, code, got, first, last, outs in reversed(res):
                    doc_out = [b.lines[i] for i in outs]
                    pat = [None if is_elision(x) else mask(x) for x in doc_out]
                    ok_out = glob_match(pat, [mask(x) for x in got])
                    if ok_out and code == want:
                        continue
                    bad = True
                    repl = rebuild(doc_out, got)
                    cmd_lines = new_lines[first:last + 1]
                    if code != want:
                        lastl = EXIT.sub("", cmd_lines[-1]).rstrip()
                        cmd_lines[-1] = lastl if code == 0 else f"{lastl}   # exit {code}"
                    start = first
                    end = (outs[-1] + 1) if outs else last + 1
                    new_lines[start:end] = cmd_lines + repl
                if bad:
                    drifts += 1
                    old = b.lines
                    print(f"DRIFT {b.where} ({secs:.2f} s)")
                    for cmd, want, code, *_ in res:
                        if code != want:
                            print(f"  exit code {code}, the doc says {want}: {cmd.splitlines()[0]}")
                    sys.stdout.writelines(difflib.unified_diff(
                        [x + "\n" for x in old], [x + "\n" for x in new_lines],
                        f"{b.where} (pasted)", f"{b.where} (binary)", n=2))
                    edits.append((b, new_lines))
            if update and edits:
                now = open(doc, encoding="utf-8").read()
                if now != text:
                    errors.append(f"{rel}: changed while the commands ran; not updated (rerun --update)")
                    continue
                lines = text.split("\n")
                for b, nl in sorted(edits, key=lambda e: -e[0].start):
                    lines[b.start + 1:b.end] = nl
                with open(doc, "w", encoding="utf-8") as f:
                    f.write("\n".join(lines))
                print(f"updated {len(edits)} block(s) of {rel}")
        bad_input = os.path.join(REPO, "docs", "bad-input.md")
        rows_rc = 0
        if bad_input in docs and not only.get(bad_input):
            print("== docs/bad-input.md rows (validation/regress/bad_input_rows.py)")
            cmd = [sys.executable, os.path.join(REPO, "validation/regress/bad_input_rows.py"), binary, bad_input]
            rows_rc = subprocess.run(cmd + (["--update"] if update else []), cwd=REPO).returncode
    finally:
        shutil.rmtree(bindir, ignore_errors=True)
    print("== pasted outputs: checked / unchecked blocks per document")
    for rel, (ck, un) in counts.items():
        if ck or un:
            print(f"  {rel}: {ck} checked, {un} unchecked")
    tot = [sum(v[0] for v in counts.values()), sum(v[1] for v in counts.values())]
    print(f"  total: {tot[0]} checked, {tot[1]} unchecked")
    for where, why in unchecked:
        print(f"  unchecked {where}: {why}")
    if times:
        print("  slowest: " + ", ".join(f"{w} {t:.1f} s" for t, w in sorted(times, reverse=True)[:4]))
    for where, secs in slow:
        print(f"  SLOW {where}: {secs:.1f} s (over 20 s: mark it unchecked or shorten it)")
    for e in errors:
        print(f"ERROR {e}")
    print(f"{drifts} drifting block(s), {len(errors)} error(s), bad-input rows "
          f"{'ok' if rows_rc == 0 else 'MISMATCH'}; {time.monotonic() - t_start:.1f} s")
    if update and drifts:
        print("updated: review `git diff` before committing")
        sys.exit(1 if errors else 0)
    sys.exit(1 if drifts or errors or rows_rc else 0)


main()
