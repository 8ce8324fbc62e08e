#!/bin/bash
# Merges the shards of examples/slurm/sweep-array.sbatch once they have all ended
# (submit.sh makes it depend on the array with afterany, so it also runs when a shard
# failed, and then lists the missing cases and exits 1). One core, a few seconds.
#
#SBATCH --job-name=resodrive-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:15:00
#SBATCH --output=resodrive-merge-%j.out
set -euo pipefail

RESODRIVE=${RESODRIVE:-resodrive}
SWEEP=${SWEEP:-sweeps/dsdf-advantage.toml}
RESULTS=${RESULTS:-$PWD/results/$(basename "$SWEEP" .toml)}

exec "$RESODRIVE" sweep merge "$RESULTS"/shard-* --out "$RESULTS/merged" --force
