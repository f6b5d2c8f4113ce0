#!/usr/bin/env bash
# Submit a sharded sweep and its merge to Slurm (docs/cluster.md):
#
#   validation/slurm/submit.sh SCENE N OUTDIR [--only LIST]
#   validation/slurm/submit.sh -- N OUTDIR [--only LIST] -- SUBCOMMAND ARGS...
#
# submits sweep.sbatch as an array of N tasks (shard K of N -> OUTDIR/shard-K.json) and
# merge.sbatch with --dependency=afterok on the array (-> OUTDIR/merged.json); prints
# "array <job id>" and "merge <job id>". --only LIST (sbatch array syntax, e.g. 2 or 1,3)
# resubmits just those indices of the same N, and a new merge after them: the way to redo a
# failed array task. Logs: OUTDIR/logs/. Extra sbatch options: $VI_SBATCH_OPTS (e.g. a
# partition or account: "-p short -A myproj").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
usage() { echo "usage: $0 SCENE N OUTDIR [--only LIST] | $0 -- N OUTDIR [--only LIST] -- SUBCOMMAND ARGS..." >&2; exit 2; }
[ $# -ge 3 ] || usage
scene=$1 n=$2 out=$3
shift 3
only=""
if [ "${1:-}" = "--only" ]; then only=${2:?}; shift 2; fi
cmd=()
if [ "$scene" = "--" ]; then
  [ "${1:-}" = "--" ] || usage
  cmd=("$@")
  [ ${#cmd[@]} -gt 0 ] || usage
else
  [ -f "$scene" ] || { echo "submit.sh: no scene file $scene" >&2; exit 2; }
  cmd=("$(cd "$(dirname "$scene")" && pwd)/$(basename "$scene")")
fi
case "$n" in ''|*[!0-9]*) echo "submit.sh: N must be an integer 1..10000 (got $n)" >&2; exit 2 ;; esac
[ "$n" -ge 1 ] && [ "$n" -le 10000 ] || { echo "submit.sh: N must be 1..10000 (got $n)" >&2; exit 2; }
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
array=${only:-1-$n}
# shellcheck disable=SC2086
jid=$(sbatch --parsable ${VI_SBATCH_OPTS:-} --array="$array" \
  --export=ALL,VI_SHARDS="$n",VI_OUTDIR="$out" \
  -o "$out/logs/sweep-%A_%a.out" "$here/sweep.sbatch" "${cmd[@]}")
jid=${jid%%;*}
# shellcheck disable=SC2086
mid=$(sbatch --parsable ${VI_SBATCH_OPTS:-} --dependency=afterok:"$jid" --kill-on-invalid-dep=yes \
  --export=ALL,VI_OUTDIR="$out" -o "$out/logs/merge-%j.out" "$here/merge.sbatch")
mid=${mid%%;*}
echo "array $jid"
echo "merge $mid"
