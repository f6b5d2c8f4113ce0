#!/usr/bin/env bash
# Render every figure scene of validation/paper/ (all but fig05a, a simulate task without a
# figure): SVG and CSV into target/figures/, a PNG (rsvg-convert, 800 px wide) into
# docs/figures/ for docs/figures.md. Usage: bash validation/paper/render.sh [BIN] [SCENE...]
# BIN defaults to target/release/vibroimpact (build it first: cargo build --release).
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${1:-target/release/vibroimpact}
shift || true
mkdir -p target/figures docs/figures
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  scenes=(validation/paper/fig*.json)
fi
for s in "${scenes[@]}"; do
  name=$(basename "$s" .json)
  [ "$name" = fig05a ] && continue
  start=$(date +%s.%N)
  "$bin" run "$s" --quiet --svg "target/figures/$name.svg" --csv "target/figures/$name.csv" > "target/figures/$name.txt"
  end=$(date +%s.%N)
  rsvg-convert -w 800 -b white "target/figures/$name.svg" -o "docs/figures/$name.png"
  printf '%-18s %6.1f s  %s\n' "$name" "$(echo "$end - $start" | bc)" "$(sed -n 2p "target/figures/$name.txt" | cut -c1-110)"
done
