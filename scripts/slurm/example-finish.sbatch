#!/bin/bash
# Written by `airgem slurm`: after every array task of 'sweep' has
# succeeded (--dependency=afterok), summarize and report /scratch/alice/results/sweep.
#SBATCH --job-name=sweep-finish
#SBATCH --cpus-per-task=8
#SBATCH --partition=standard
#SBATCH --time=4:00:00
#SBATCH --mem=8G
#SBATCH --account=myproject
#SBATCH --output=/scratch/alice/results/sweep/slurm/logs/finish-%j.out
set -euo pipefail
'/home/alice/airgem/target/release/airgem' summarize '/scratch/alice/results/sweep'
'/home/alice/airgem/target/release/airgem' report '/scratch/alice/results/sweep'
'/home/alice/airgem/target/release/airgem' status '/scratch/alice/results/sweep'
