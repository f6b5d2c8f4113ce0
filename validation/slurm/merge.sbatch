#!/usr/bin/env bash
#SBATCH --job-name=vi-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
# Merge the shard documents of one sweep (docs/cluster.md), submitted by submit.sh with
# --dependency=afterok:<array job>, so it runs only when every array task succeeded.
#
#   sbatch --dependency=afterok:JOB --export=ALL,VI_OUTDIR=DIR merge.sbatch
#
# Runs `vibroimpact merge DIR/shard-*.json --out DIR/merged.json`: every shard document present
# is passed, so a missing or repeated shard, or one of another study, is reported by merge
# itself (exit 2, naming the file). VI_MERGED overrides the output name.
set -euo pipefail
OUT=${VI_OUTDIR:?"set VI_OUTDIR (the shard documents' directory)"}
cd "${SLURM_SUBMIT_DIR:-.}"
if [ -z "${VI_BIN:-}" ]; then
  if [ -x target/release/vibroimpact ]; then VI_BIN=$PWD/target/release/vibroimpact; else VI_BIN=vibroimpact; fi
fi
merged=${VI_MERGED:-$OUT/merged.json}
shopt -s nullglob
shards=("$OUT"/shard-*.json)
echo "vi-merge: ${#shards[@]} shard document(s) in $OUT, job ${SLURM_JOB_ID:-?}"
"$VI_BIN" merge "${shards[@]}" --out "$merged"
echo "vi-merge: -> $merged"
