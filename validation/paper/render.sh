#!/usr/bin/env bash
# Render every figure scene of validation/paper/ (all but fig05a, a simulate task without a
# figure): SVG, CSV and the printed report (NAME.txt) into target/figures/, a PNG
# (rsvg-convert, 800 px wide) into docs/figures/ for docs/figures.md. Wear scenes write four
# figures (NAME-ratio, NAME-work, NAME-gaps and, with orbits_at, NAME-orbits); manifold and
# basin scenes go to docs/figures/manifolds/ (docs/manifolds.md; a basin has no CSV).
# Usage: bash validation/paper/render.sh [BIN] [SCENE...]
# BIN defaults to target/release/vibroimpact (build it first: cargo build --release).
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${1:-target/release/vibroimpact}
shift || true
mkdir -p target/figures docs/figures docs/figures/manifolds
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  scenes=(validation/paper/fig*.json)
fi
for s in "${scenes[@]}"; do
  name=$(basename "$s" .json)
  [ "$name" = fig05a ] && continue
  kind=$(grep -o '"kind": *"[a-z]*"' "$s" | head -1 | sed 's/.*"\([a-z]*\)"$/\1/')
  t="target/figures/$name"
  start=$(date +%s.%N)
  case "$kind" in
    wear) "$bin" run "$s" --quiet --svg "$t" --csv "$t.csv" > "$t.txt" ;;
    basin) "$bin" run "$s" --quiet --svg "$t.svg" > "$t.txt" ;;
    *) "$bin" run "$s" --quiet --svg "$t.svg" --csv "$t.csv" > "$t.txt" ;;
  esac
  end=$(date +%s.%N)
  case "$kind" in
    wear)
      for f in "$t"-*.svg; do
        rsvg-convert -w 800 -b white "$f" -o "docs/figures/$(basename "$f" .svg).png"
      done ;;
    manifold|basin) rsvg-convert -w 800 -b white "$t.svg" -o "docs/figures/manifolds/$name.png" ;;
    *) rsvg-convert -w 800 -b white "$t.svg" -o "docs/figures/$name.png" ;;
  esac
  printf '%-22s %6.1f s  %s\n' "$name" "$(echo "$end - $start" | bc)" "$(sed -n 2p "$t.txt" | cut -c1-110)"
done
