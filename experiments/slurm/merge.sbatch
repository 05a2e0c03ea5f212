#!/bin/bash
# Joins the shard folders of experiments/slurm/campaign.sbatch into $OUT/merged and writes its report.
#SBATCH --job-name=scara-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=slurm-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT to the folder of the campaign}" "${SHARDS:?set SHARDS to the number of array tasks}"
bin=${SCARA_BIN:-build/scara-balance}
shards=()
for i in $(seq 1 "$SHARDS"); do shards+=("$OUT/shard_$i"); done
"$bin" experiment merge "${shards[@]}" --output-dir "$OUT/merged"
"$bin" experiment report "$OUT/merged"
