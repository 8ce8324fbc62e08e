#!/bin/bash
# One shard of a resodrive sweep per task of a Slurm job array.
#
#   sbatch --export=ALL,SWEEP=sweeps/dsdf-advantage.toml,RESULTS=/shared/results/dsdf examples/slurm/sweep-array.sbatch
#
# Task K of the N tasks runs the cases whose plan index i has i mod N = K (`--shard slurm`
# reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT), on all the
# cores Slurm gave it, into $RESULTS/shard-K on the shared filesystem. A task that is
# pre-empted or requeued reruns the same command, which skips the cases already finished.
# examples/slurm/submit.sh submits this array and the merge job that waits for it.
#
#SBATCH --job-name=resodrive-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=1G
#SBATCH --time=01:00:00
#SBATCH --requeue
#SBATCH --output=resodrive-sweep-%A_%a.out
set -euo pipefail

RESODRIVE=${RESODRIVE:-resodrive}
SWEEP=${SWEEP:-sweeps/dsdf-advantage.toml}
RESULTS=${RESULTS:-$PWD/results/$(basename "$SWEEP" .toml)}
: "${SLURM_ARRAY_TASK_ID:?run me as a Slurm array task (or set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT)}"

# The directory is named after the 0-based shard, so arrays starting at 1 work too.
shard=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} ))
mkdir -p "$RESULTS"
exec "$RESODRIVE" sweep run "$SWEEP" \
    --out "$RESULTS/shard-$shard" \
    --shard slurm \
    --jobs "${SLURM_CPUS_PER_TASK:-0}"
