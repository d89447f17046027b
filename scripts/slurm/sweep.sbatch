#!/bin/bash
# One shard of an amm-sweep per task of a Slurm job array.
#
#   sbatch --array=0-(N-1) scripts/slurm/sweep.sbatch SWEEP.ini OUT
#   build/bin/amm-sweep --merge OUT/shard_* --out OUT/merged        (when the array is done)
#
# Array task K of N runs `amm-sweep SWEEP.ini --shard K/N --out OUT/shard_K`
# with --jobs = the CPUs Slurm gave the task (--cpus-per-task, 2 below); K and
# N come from the array's own indices (any --array=A-B with step 1). The
# binaries are taken from $AMM_BIN if set, else build/bin of the folder sbatch
# was called from (sbatch exports the caller's environment by default). Paths
# relative to that folder are fine: the task starts there.
#SBATCH --job-name=amm-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=amm-sweep-%A_%a.log
set -euo pipefail

if [ $# -ne 2 ]; then
    echo "usage: sbatch --array=0-(N-1) $0 SWEEP.ini OUT" >&2
    exit 2
fi
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
    echo "sweep.sbatch: not an array task (submit with sbatch --array=0-(N-1))" >&2
    exit 2
fi
sweep=$1
out=$2
bin=${AMM_BIN:-${SLURM_SUBMIT_DIR:-$PWD}/build/bin}
min=${SLURM_ARRAY_TASK_MIN:-0}
max=${SLURM_ARRAY_TASK_MAX:-$SLURM_ARRAY_TASK_ID}
k=$((SLURM_ARRAY_TASK_ID - min))
n=$((max - min + 1))
exec "$bin/amm-sweep" "$sweep" --out "$out/shard_$k" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}"
