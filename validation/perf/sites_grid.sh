#!/usr/bin/env bash
# The cost per forcing period of the many-site rod over a grid of elements and sites, one
# binary against another in the same run (docs/performance.md, "The grid against the issue's
# main, same run"): `simulate --omega 6.5 --quiet` from rest, two-sided sites (gaps 1) at nodes
# `e k / s` as in benches/sites_scaling.rs, the full model of both binaries and the reduced
# model (`reduction.modes=M`) of the new one. Each cell runs P1 and P2 periods (A B A B: old,
# new, new reduced, for P1 then P2) and reports the user CPU seconds of the difference per
# period, `(t(P2) - t(P1)) / (P2 - P1)`, so the set-up and the first P1 periods' state builds
# drop out, and the peak resident MiB of the P2 run. One round: the machine is shared, read
# the ratios, not the absolute figures.
#
#   bash validation/perf/sites_grid.sh OLD NEW [CELLS]
#
# CELLS (default below): "e:s:P1:P2 ...", the windows chosen so that each binary's difference
# is seconds of CPU time (`/usr/bin/time` counts hundredths). A run past TIMEOUT seconds (default 300) or the
# address-space cap LIMIT_KB (default 16 GiB; the old main's tables had no bound) is reported
# as `>T s` or `>LIMIT`.
set -uo pipefail
cd "$(dirname "$0")/../.."
if [[ $# -lt 2 ]]; then
    echo "usage: bash validation/perf/sites_grid.sh OLD NEW [CELLS]" >&2
    exit 2
fi
old="$1"
new="$2"
cells="${3:-8:1:1000:101000 8:8:100:5100 16:1:1000:51000 16:8:100:3100 16:16:50:1050 32:1:500:20500 32:8:50:1050 32:16:20:220 64:1:200:5200 64:8:20:120 64:16:10:50 128:1:100:1100 128:8:10:30 128:16:5:15}"
modes="${MODES:-8}"
timeout_s="${TIMEOUT:-300}"
limit_kb="${LIMIT_KB:-16777216}"
sets() {
    local e=$1 s=$2 k out="--set beam.elements=$1"
    for ((k = 1; k <= s; k++)); do
        if ((k == s)); then
            out="$out --set contact.node=$((e * k / s))"
        else
            out="$out --set contacts.$k.node=$((e * k / s))"
        fi
    done
    echo "$out"
}
# One run: prints "user_s peak_mib", or "timeout" / "failed".
one() {
    local bin=$1 periods=$2
    shift 2
    local f
    f=$(mktemp)
    (ulimit -v "$limit_kb"; timeout "$timeout_s" /usr/bin/time -f "%U %M" -o "$f" \
        "$bin" simulate --omega 6.5 --periods "$periods" --quiet "$@" >/dev/null 2>&1)
    local rc=$?
    if ((rc == 124)); then
        echo "timeout"
    elif ((rc != 0)); then
        echo "failed"
    else
        awk '{printf "%s %d\n", $1, $2 / 1024}' "$f"
    fi
    rm -f "$f"
}
per_period() {
    # $1 $2: the P1 and P2 results, $3 $4: P1 P2
    if [[ "$1" == timeout || "$2" == timeout ]]; then echo ">${timeout_s} s"; return; fi
    if [[ "$1" == failed || "$2" == failed ]]; then echo ">LIMIT"; return; fi
    awk -v a="${1% *}" -v b="${2% *}" -v p="$3" -v q="$4" 'BEGIN { printf "%.4g", 1e3 * (b - a) / (q - p) }'
}
ratio() {
    awk -v a="$1" -v b="$2" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.3gx", a / b; else printf "-" }'
}
echo "| elements | sites | periods | old full: ms / period | new full | old / new | new m = $modes | old full / m = $modes | peak MiB old / new / m = $modes |"
echo "|---|---|---|---|---|---|---|---|---|"
for cell in $cells; do
    IFS=: read -r e s p1 p2 <<<"$cell"
    args=$(sets "$e" "$s")
    # shellcheck disable=SC2086
    o1=$(one "$old" "$p1" $args); n1=$(one "$new" "$p1" $args); r1=$(one "$new" "$p1" $args --set reduction.modes="$modes")
    # shellcheck disable=SC2086
    o2=$(one "$old" "$p2" $args); n2=$(one "$new" "$p2" $args); r2=$(one "$new" "$p2" $args --set reduction.modes="$modes")
    op=$(per_period "$o1" "$o2" "$p1" "$p2")
    np=$(per_period "$n1" "$n2" "$p1" "$p2")
    rp=$(per_period "$r1" "$r2" "$p1" "$p2")
    echo "| $e | $s | $p1-$p2 | $op | $np | $(ratio "$op" "$np") | $rp | $(ratio "$op" "$rp") | ${o2#* } / ${n2#* } / ${r2#* } |"
done
