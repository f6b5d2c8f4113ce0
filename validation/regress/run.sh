#!/usr/bin/env bash
# Bit-identity check of the command line: runs every command of commands.txt, every row of
# docs/bad-input.md that starts with `vibroimpact`, and the golden-snapshot tests, and writes
# each command's stdout, stderr, exit code and every file it created into OUT_DIR. Run it
# before and after a change and diff the two directories:
#
#   validation/regress/run.sh /tmp/regress-before      # on the old tree
#   validation/regress/run.sh /tmp/regress-after       # on the new tree
#   diff -r /tmp/regress-before /tmp/regress-after     # empty = bit-identical
#
# Options (environment): BIN=path to the binary (default: builds target/release/vibroimpact),
# GOLDEN=0 skips the golden tests (they take a few minutes), TIMEOUT=seconds per command (120).
set -u
REPO=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${1:?usage: run.sh OUT_DIR}
mkdir -p "$OUT"; OUT=$(cd "$OUT" && pwd)
TIMEOUT=${TIMEOUT:-120}
if [ -z "${BIN:-}" ]; then
  (cd "$REPO" && cargo build --release --quiet) || exit 1
  BIN=$REPO/target/release/vibroimpact
fi
# clap prints the program's file name in usage lines: run BIN through a link named vibroimpact
LINKDIR=$(mktemp -d); ln -s "$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")" "$LINKDIR/vibroimpact"
BIN=$LINKDIR/vibroimpact
export REPO BIN

# The input files of docs/bad-input.md ("Input files used above"), rebuilt from its table.
FIX=$(mktemp -d)
cp "$REPO"/validation/regress/fixtures/* "$FIX"/
python3 - "$REPO/docs/bad-input.md" "$FIX" <<'PY'
import re, sys
text = open(sys.argv[1]).read().split("## Input files used above", 1)[1].split("\n## ", 1)[0]
for name, body in re.findall(r"^\| `([^`]+\.json)` \| `` (.*) `` \|$", text, re.M):
    open(f"{sys.argv[2]}/{name}", "w").write(body + "\n")
PY

# The commands: commands.txt, then the bad-input rows.
LIST=$(mktemp)
grep -v '^\s*\(#\|$\)' "$REPO/validation/regress/commands.txt" > "$LIST"
grep -o '^| `vibroimpact[^|]*\(\\|[^|]*\)*` |' "$REPO/docs/bad-input.md" \
  | sed 's/^| `//; s/` |$//; s/\\|/|/g' >> "$LIST"

n=0
while IFS= read -r cmd; do
  n=$((n + 1)); id=$(printf %03d $n)
  work=$(mktemp -d); cp -r "$FIX"/. "$work"/
  printf '%s\n' "$cmd" > "$OUT/$id.cmd"
  (cd "$work" && vibroimpact() { "$BIN" "$@"; } && export -f vibroimpact 2>/dev/null
   timeout "$TIMEOUT" bash -c "vibroimpact() { \"\$BIN\" \"\$@\"; }; $cmd" \
     > "$OUT/$id.stdout" 2> "$OUT/$id.stderr"; echo $? > "$OUT/$id.rc")
  # wall-clock times are the only output that may differ between two runs: masked
  sed -i -E 's/[0-9.]+ s \([0-9]+ iterates\/s\)/T s (N iterates\/s)/; s/candidates in [0-9.]+ s/candidates in T s/; s/"seconds":[0-9.eE+-]+/"seconds":T/; s/: [0-9.]+ s \([0-9.]+ ms per cell\)/: T s (T ms per cell)/' "$OUT/$id.stdout"
  # `... | head -1` (docs/bad-input.md) may or may not see the closed pipe: that line is masked
  sed -i '/^error: stdout: Broken pipe (os error 32)$/d' "$OUT/$id.stderr"
  # every file the command created (fixtures excluded)
  (cd "$work" && for f in $(find . -type f | sort); do
     if [ ! -e "$FIX/$f" ]; then mkdir -p "$OUT/$id.files/$(dirname "$f")"; cp "$f" "$OUT/$id.files/$f"; fi
   done)
  rm -rf "$work"
done < "$LIST"
rm -rf "$FIX" "$LIST" "$LINKDIR"
echo "ran $n commands into $OUT"

if [ "${GOLDEN:-1}" != 0 ]; then
  # The golden snapshots (golden/*.snap) through their tests: pass/fail and the test names.
  (cd "$REPO" && for t in $( (grep -l 'golden' tests/*.rs | xargs -r -n1 basename | sed 's/\.rs$//'; \
                  grep -rl 'golden' tests/*/ --include=*.rs | grep -v '^tests/support/' | cut -d/ -f2) | sort -u); do
     INSTA_UPDATE=no cargo test --release --test "$t" 2>&1 \
       | grep -E '^test |^test result' | sed 's/ finished in .*//' | sort > "$OUT/golden-$t.txt"
   done)
  sha256sum "$REPO"/golden/*.snap | sed "s#$REPO/##" > "$OUT/golden-snapshots.sha256"
fi
