#!/usr/bin/env bash
# The Slurm test (run by .ci/run): start a single-node cluster (cluster.sh), and for
# every case below submit the sweep as an array of N tasks plus the dependent merge
# (submit.sh), wait, compare the merged document byte for byte with the unsharded run, redo one
# array index (delete its document, resubmit it with --only K) and compare again, check that a
# merge with a missing shard and with a repeated one exits 2, then stop the daemons.
#
# Skips (exit 0, a SKIP line) where the cluster cannot be installed (cluster.sh).
# Bounded: each wait is at most $VI_SLURM_TIMEOUT seconds (default 300), after which the
# queue, the job states and the Slurm logs are printed and the test fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
here="$root/validation/slurm"
cd "$root"
export VI_SLURM_DIR=${VI_SLURM_DIR:-/tmp/vi-slurm}
TIMEOUT=${VI_SLURM_TIMEOUT:-300}
work=${VI_SLURM_WORK:-$root/target/slurm-test}

# The cases: name | how to run the whole task unsharded | what to shard | N | a command
# writing shard 1/N of a different study (to FILE, appended as --out FILE).
# "what to shard" is a scene file, or "-- SUBCOMMAND ARGS..." (see sweep.sbatch).
# montecarlo: 1,000 samples over load seeds and both gaps; the foreign part is
# shard 1/4 of the same study with another study seed.
CASES=(
  "calibrate|run validation/slurm/cases/calibrate.json|validation/slurm/cases/calibrate.json|4|run validation/slurm/cases/calibrate-other.json --quiet --shard 1/4"
  "map|run validation/slurm/cases/map.json|validation/slurm/cases/map.json|4|map --model sdof --set sdof.zeta=0.01 --param omega --from 4 --to 5 --steps 12 --param2 sdof.beta --from2 40 --to2 55 --steps2 8 --transient 300 --iterates 100 --follow --quiet --shard 1/4"
  "diagram|run validation/slurm/cases/diagram.json|validation/slurm/cases/diagram.json|4|diagram --model sdof --set sdof.beta=50 --param omega --from 3.5 --to 5 --steps 48 --transient 300 --keep 100 --quiet --shard 1/4"
  "basin|run validation/slurm/cases/basin.json|validation/slurm/cases/basin.json|4|basin --model sdof --set sdof.beta=41.1 --set sdof.zeta=0.0051 --omega 4.4 --continue-from 4.8 --grid 8 --max-iter 300 --length 0 --shard 1/4"
  "montecarlo|run validation/slurm/cases/montecarlo.json|validation/slurm/cases/montecarlo.json|4|montecarlo --band 0.2,8 --rms 0.015 --seed 18 --samples 1000 --vary contact.gap1=normal:1,0.05 --vary contact.gap2=normal:1,0.05 --batch-factor 0.25 --transient-factor 0.5 --depth 0.1 --quiet --shard 1/4"
)
# VI_SLURM_CASES="name name ...": run only these cases (default: all).
if [ -n "${VI_SLURM_CASES:-}" ]; then
  sel=()
  for case in "${CASES[@]}"; do
    for want in $VI_SLURM_CASES; do [ "${case%%|*}" = "$want" ] && sel+=("$case"); done
  done
  CASES=("${sel[@]}")
fi

fail() { echo "FAIL: slurm test: $*" >&2; diagnostics; exit 1; }
diagnostics() {
  echo "---- squeue"; squeue 2>&1 || true
  echo "---- sacct/scontrol"; scontrol show jobs 2>&1 | grep -E "JobId|JobState|Reason|ExitCode" | head -40 || true
  for f in "$work"/*/logs/*.out; do [ -f "$f" ] && { echo "---- $f"; tail -20 "$f"; }; done
  "$here/cluster.sh" logs || true
}
cleanup() { "$here/cluster.sh" stop >/dev/null 2>&1 || true; }

rm -f "$VI_SLURM_DIR/skip"
"$here/cluster.sh" stop >/dev/null 2>&1 || true
"$here/cluster.sh" start </dev/null
if [ -f "$VI_SLURM_DIR/skip" ]; then exit 0; fi
trap cleanup EXIT
# shellcheck disable=SC1091
. "$VI_SLURM_DIR/env"

# The program: $VI_BIN if set, else this checkout's release build.
if [ -z "${VI_BIN:-}" ]; then
  cargo build --release --quiet
  VI_BIN=$root/target/release/vibroimpact
fi
bin=$VI_BIN
export VI_BIN

# wait_jobs JOBID...: until none is pending or running; fail if any did not complete.
wait_jobs() {
  local t0=$SECONDS ids
  ids=$(IFS=,; echo "$*")
  while squeue -h -j "$ids" -o '%i' 2>/dev/null | grep -q .; do
    [ $((SECONDS - t0)) -lt "$TIMEOUT" ] || fail "jobs $ids not done after ${TIMEOUT}s"
    sleep 1
  done
  local bad
  bad=$(scontrol show job "$ids" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | grep -v COMPLETED || true)
  [ -z "$bad" ] || fail "jobs $ids: $(echo "$bad" | sort | uniq -c | tr '\n' ' ')"
  echo "  jobs $ids completed in $((SECONDS - t0)) s"
}

expect_exit2() {
  local what=$1; shift
  local rc=0
  "$@" >"$work/last.out" 2>"$work/last.err" || rc=$?
  [ "$rc" = 2 ] || fail "$what: exit $rc, expected 2 ($(cat "$work/last.err"))"
  echo "  $what: exit 2: $(head -c 300 "$work/last.err")"
}

rm -rf "$work"; mkdir -p "$work"
total0=$SECONDS
for case in "${CASES[@]}"; do
  IFS='|' read -r name whole shard n foreign <<<"$case"
  dir="$work/$name"; mkdir -p "$dir"
  echo "== slurm case $name: $n array tasks"
  t0=$SECONDS
  # shellcheck disable=SC2086
  "$bin" $whole --out "$dir/whole.json" --quiet >"$dir/whole.log"
  echo "  unsharded run: $((SECONDS - t0)) s"
  read -r -a shard_args <<<"$shard"
  if [ "${shard_args[0]}" = "--" ]; then sub=(-- "$n" "$dir/out" -- "${shard_args[@]:1}"); else sub=("${shard_args[0]}" "$n" "$dir/out"); fi
  t0=$SECONDS
  ids=$("$here/submit.sh" "${sub[@]}")
  echo "$ids" | sed 's/^/  submitted /'
  arr=$(echo "$ids" | awk '$1=="array"{print $2}'); mrg=$(echo "$ids" | awk '$1=="merge"{print $2}')
  wait_jobs "$arr" "$mrg"
  echo "  array + merge: $((SECONDS - t0)) s"
  for k in $(seq "$n"); do [ -s "$dir/out/shard-$k.json" ] || fail "$name: no shard document $k"; done
  cmp "$dir/out/merged.json" "$dir/whole.json" || fail "$name: merged != unsharded"
  echo "  merged == unsharded ($(wc -c <"$dir/whole.json") bytes)"
  # Redo one array index: lose shard 2's document, resubmit index 2 alone, merge again.
  cp "$dir/out/shard-2.json" "$dir/shard-2.first.json"
  rm "$dir/out/shard-2.json" "$dir/out/merged.json"
  expect_exit2 "merge with shard 2 missing" "$bin" merge "$dir"/out/shard-*.json --out "$dir/missing.json"
  t0=$SECONDS
  ids=$("$here/submit.sh" "${sub[@]}" --only 2)
  echo "$ids" | sed 's/^/  resubmitted /'
  arr=$(echo "$ids" | awk '$1=="array"{print $2}'); mrg=$(echo "$ids" | awk '$1=="merge"{print $2}')
  wait_jobs "$arr" "$mrg"
  cmp "$dir/out/shard-2.json" "$dir/shard-2.first.json" || fail "$name: resubmitted shard 2 differs from the first run"
  cmp "$dir/out/merged.json" "$dir/whole.json" || fail "$name: re-merged != unsharded"
  echo "  resubmitted index 2 and re-merged: == unsharded ($((SECONDS - t0)) s)"
  expect_exit2 "merge with shard 1 repeated" "$bin" merge "$dir"/out/shard-*.json "$dir/out/shard-1.json" --out "$dir/repeated.json"
  if [ -n "$foreign" ]; then
    # shellcheck disable=SC2086
    "$bin" $foreign --out "$dir/foreign-1.json" >/dev/null
    expect_exit2 "merge with shard 1 of another study" "$bin" merge "$dir/foreign-1.json" "$dir"/out/shard-[2-9]*.json --out "$dir/foreign.json"
  fi
  echo "  shard documents:"; (cd "$dir/out" && ls -l shard-*.json merged.json | awk '{print "    " $5 " bytes  " $9}')
done
echo "== slurm test passed: ${#CASES[@]} case(s) in $((SECONDS - total0)) s"
