#!/bin/bash
# A sweep as a Slurm array job (docs/SWEEPS.md): task I of N runs the cases whose index is
# I - 1 modulo N into shards/I; sweep-merge then joins the shards into one table.
#
# Submit from the folder the paths below are relative to (the repository's root here), with
# `sacm` on the PATH of the compute nodes, and the merge to start once every task succeeded:
#
#   jid=$(sbatch --parsable docs/examples/sweep-slurm.sh)
#   sbatch --dependency=afterok:$jid --wrap 'sacm sweep-merge shards/* --out out/sweep-thesis-cycle'
#
# A task that failed or ran out of time resumes its shard when resubmitted alone (its done
# cases are skipped): sbatch --array=3 docs/examples/sweep-slurm.sh
#
# Every task must use the same sweep path: a relative scenario path enters the sweep's
# fingerprint as spelled, and sweep-merge refuses folders of another fingerprint.
#SBATCH --job-name=sacm-sweep
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=sacm-sweep-%A_%a.out
set -euo pipefail

SWEEP=sweeps/thesis-cycle.toml
N=8   # the number of shards: the upper end of --array above. Not SLURM_ARRAY_TASK_COUNT,
      # which is 1 when a single task is resubmitted with --array=I.

sacm sweep "$SWEEP" \
    --shard "${SLURM_ARRAY_TASK_ID}/${N}" \
    --jobs "${SLURM_CPUS_PER_TASK}" \
    --out "shards/${SLURM_ARRAY_TASK_ID}"
