#!/usr/bin/env bash
#SBATCH --job-name=vi-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
# One shard of a sharded vibroimpact task, as a Slurm array task (docs/cluster.md).
#
#   sbatch --array=1-N --export=ALL,VI_SHARDS=N,VI_OUTDIR=DIR sweep.sbatch SCENE.json
#   sbatch --array=1-N --export=ALL,VI_SHARDS=N,VI_OUTDIR=DIR sweep.sbatch -- SUBCOMMAND ARGS...
#
# Array task K writes DIR/shard-K.json (atomically: the program writes a temporary file and
# renames it), and its log goes where sbatch's -o says (submit.sh: DIR/logs/).
#  - SCENE.json: `vibroimpact run SCENE --shard K/N --out DIR/shard-K.json` (a scene whose task
#    shards: `diagram`, `map`, `calibrate`, `basin`, `montecarlo`).
#  - -- SUBCOMMAND ARGS...: `vibroimpact SUBCOMMAND ARGS... --shard K/N --out DIR/shard-K.json`
#    (`diagram ...`, `map ...`; not `basin ...`, which has no --quiet: use a scene).
# N is VI_SHARDS, not SLURM_ARRAY_TASK_COUNT: a resubmission of one index (`--array=2`) has a
# task count of 1 but is still shard 2 of N. VI_BIN is the program (default: target/release/
# vibroimpact under the submission directory, else `vibroimpact` on PATH). VI_THREADS sets
# --threads where the subcommand has it (default: the CPUs Slurm gave the task).
set -euo pipefail
K=${SLURM_ARRAY_TASK_ID:?"not an array task: submit with sbatch --array=1-N"}
N=${VI_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?}}
OUT=${VI_OUTDIR:?"set VI_OUTDIR (the shard documents' directory)"}
cd "${SLURM_SUBMIT_DIR:-.}"
if [ -z "${VI_BIN:-}" ]; then
  if [ -x target/release/vibroimpact ]; then VI_BIN=$PWD/target/release/vibroimpact; else VI_BIN=vibroimpact; fi
fi
mkdir -p "$OUT"
dest="$OUT/shard-$K.json"
echo "vi-sweep: shard $K/$N on $(hostname -s), job ${SLURM_ARRAY_JOB_ID:-?}_$K, $(date -u +%FT%TZ)"
t0=$(date +%s.%N)
if [ "${1:-}" = "--" ]; then
  shift
  "$VI_BIN" "$@" --shard "$K/$N" --out "$dest" --quiet
else
  scene=${1:?"usage: sweep.sbatch SCENE.json | -- SUBCOMMAND ARGS..."}
  "$VI_BIN" run "$scene" --shard "$K/$N" --out "$dest" --quiet
fi
echo "vi-sweep: shard $K/$N done in $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.2f", b - a}') s -> $dest"
