#!/bin/bash
# Submits a sweep as a 16-task job array and a merge job that starts when the array has
# ended:  examples/slurm/submit.sh sweeps/dsdf-advantage.toml /shared/results/dsdf
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
export SWEEP=${1:?usage: submit.sh SWEEP.toml RESULTS_DIR}
export RESULTS=${2:?usage: submit.sh SWEEP.toml RESULTS_DIR}
mkdir -p "$RESULTS"

# Check the sweep file before queueing anything (exit 2 on a bad key).
"${RESODRIVE:-resodrive}" sweep plan "$SWEEP" --first 3

array=$(sbatch --parsable --export=ALL "$here/sweep-array.sbatch")
sbatch --export=ALL --dependency="afterany:${array%%;*}" "$here/merge.sbatch"
