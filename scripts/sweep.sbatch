#!/bin/bash
# The Table 3 sweep as a Slurm job array (docs/sph.md): each task runs its
# shard of the (target, speed) jobs; `penfit sph merge sweep --name table3`
# joins them when every task has finished. Submit from the repository:
#   sbatch scripts/sweep.sbatch
#SBATCH --array=1-8
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
set -euo pipefail
"${PENFIT:-penfit}" sph sweep --targets "${TARGETS:-aluminium-1,aluminium-2}" \
    --speeds "${SPEEDS:-0.5:2.5:0.5km/s}" --mass 3.6g --diameter 6.4mm \
    --resolution "${RESOLUTION:-paper}" --out "${OUT:-sweep}" --skip-done --quiet
