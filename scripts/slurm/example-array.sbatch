#!/bin/bash
# Written by `airgem slurm`: experiment 'sweep' (fnv1a64:051745b57f6bdf57) as 16 shards into
# /scratch/alice/results/sweep, one array task per shard. Check with `airgem status /scratch/alice/results/sweep`;
# resubmit what is missing with `airgem slurm --resubmit /scratch/alice/results/sweep`.
#SBATCH --job-name=sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --partition=standard
#SBATCH --time=4:00:00
#SBATCH --mem=8G
#SBATCH --account=myproject
#SBATCH --output=/scratch/alice/results/sweep/slurm/logs/array-%A_%a.out
set -euo pipefail
# The shard count, fixed: on a resubmission of some indices,
# SLURM_ARRAY_TASK_COUNT is not N.
N=16
exec '/home/alice/airgem/target/release/airgem' run '/scratch/alice/results/sweep/slurm/manifest.json' --out '/scratch/alice/results/sweep' \
  --shard "${SLURM_ARRAY_TASK_ID}/${N}" --threads "${SLURM_CPUS_PER_TASK}" --quiet
