#!/usr/bin/env bash
# Whole-process paired timings of the speed cases (docs/performance.md, "Issue 13, fifth
# session"): two or more `vibroimpact` binaries run the same commands in turn (A B A B ...),
# ROUNDS times, and each case's line gives the median user CPU time of each binary and the
# median of the per-round ratios to the first binary. User CPU time, not wall time: the
# machine is shared, and every case below runs on one thread.
#
#   bash validation/perf/pairs.sh [--rounds R] [--calibrate] OLD NEW [NEWER ...]
#
# Cases (R rounds each; the figures beside them are the issue's "now" and goal):
#   period-one  uncalibrated beam at 6.505, 100000 periods from rest (73k -> 150k periods/s)
#   chaotic     default beam at 6.505 from rest, 50000 periods        (31-55 -> 15 us/period)
#   8/16/32 el  uncalibrated placement of the growth table (contact node 3e/4, force node e/2),
#               period one at 6.505: 40000 / 20000 / 10000 periods    (205 -> 100 us at 32)
#   fig02b      `run validation/paper/fig02b.json`                     (6.8 -> 3 s)
#   calibrate   `calibrate --scene validation/calibrate.json`, once per binary, wall and user
#               time on 2 threads (8 -> 3 min); only with --calibrate (several minutes).
# Outputs are discarded; each binary's first-round output of every case is kept in
# $OUT (default target/perf-pairs) to compare (identical for bit-identical builds).
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=5
calib=0
while [[ $# -gt 0 ]]; do
    case "$1" in
        --rounds) rounds="$2"; shift 2 ;;
        --calibrate) calib=1; shift ;;
        *) break ;;
    esac
done
if [[ $# -lt 2 ]]; then
    echo "usage: bash validation/perf/pairs.sh [--rounds R] [--calibrate] OLD NEW [NEWER ...]" >&2
    exit 2
fi
bins=("$@")
out="${OUT:-target/perf-pairs}"
mkdir -p "$out"
unc="--set beam.omega0=fe_fundamental"
el() { echo "$unc --set beam.elements=$1 --set contact.node=$((3 * $1 / 4)) --set force.node=$(($1 / 2))"; }
declare -A cmd=(
    [period-one]="simulate --omega 6.505 --periods 100000 $unc --set force.node=2"
    [chaotic]="simulate --omega 6.505 --periods 50000"
    [8-el]="simulate --omega 6.505 --periods 40000 $(el 8)"
    [16-el]="simulate --omega 6.505 --periods 20000 $(el 16)"
    [32-el]="simulate --omega 6.505 --periods 10000 $(el 32)"
    [fig02b]="run validation/paper/fig02b.json"
)
order=(period-one chaotic 8-el 16-el 32-el fig02b)
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
utime() { # binary, case, round -> user seconds
    local f="$out/$(basename "$1").$2.txt"
    /usr/bin/time -o "$out/time" -f "%U" "$1" ${cmd[$2]} > "$f.tmp" 2>/dev/null
    if [[ "$3" == 1 ]]; then mv "$f.tmp" "$f"; else rm -f "$f.tmp"; fi
    tail -1 "$out/time"
}
printf '| case | %s | ratios to %s (median of rounds) |\n' "$(printf '%s (user s, median) | ' "${bins[@]##*/}" | sed 's/ | $//')" "${bins[0]##*/}"
for c in "${order[@]}"; do
    declare -A ts=()
    for ((r = 1; r <= rounds; r++)); do
        for b in "${bins[@]}"; do ts[$b]+="$(utime "$b" "$c" "$r") "; done
    done
    line="| $c |"
    for b in "${bins[@]}"; do line+=" $(tr ' ' '\n' <<< "${ts[$b]}" | grep . | median) |"; done
    for b in "${bins[@]:1}"; do
        line+=" $(paste <(tr ' ' '\n' <<< "${ts[${bins[0]}]}" | grep .) <(tr ' ' '\n' <<< "${ts[$b]}" | grep .) \
            | awk '{printf "%.4f\n", $2 / $1}' | median)"
    done
    echo "$line |"
done
if [[ $calib == 1 ]]; then
    for b in "${bins[@]}"; do
        /usr/bin/time -o "$out/time" -f "%e s wall, %U s user" "$b" calibrate \
            --scene validation/calibrate.json --quiet > "$out/$(basename "$b").calibrate.txt" 2>/dev/null
        echo "| calibrate (${b##*/}) | $(tail -1 "$out/time") |"
    done
fi
