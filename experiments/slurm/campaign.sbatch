#!/bin/bash
# A campaign on a Slurm cluster: one array task per shard, each on one node's cores, then one merge job.
#
#   EXP=experiments/region_of_attraction.yaml OUT=/scratch/$USER/roa
#   jid=$(sbatch --parsable --array=1-16 --export=ALL,EXP=$EXP,OUT=$OUT experiments/slurm/campaign.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,OUT=$OUT,SHARDS=16 experiments/slurm/merge.sbatch
#
# Every task runs shard I/N of the same experiment file with the same build (the merge refuses shards of two
# revisions or two experiments); a task that is requeued or re-submitted resumes its shard's folder (finished
# cases are not run again). Cases of the threaded NMPC run on the wall clock: give them whole nodes.
#SBATCH --job-name=scara-campaign
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${EXP:?set EXP to the experiment file}" "${OUT:?set OUT to the folder of the campaign}"
shards=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?submit as an array job (--array=1-N), or set SHARDS}}
index=${SLURM_ARRAY_TASK_ID}
bin=${SCARA_BIN:-build/scara-balance}
"$bin" experiment run "$EXP" --output-dir "$OUT/shard_$index" --shard "$index/$shards" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}"
