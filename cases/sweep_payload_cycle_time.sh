#!/usr/bin/env bash
# Example sweep: payload x cycle time over one base case, gathered into one CSV.
# Copy it and change the loops.  Usage:
#   cases/sweep_payload_cycle_time.sh [BASE_CASE] [CSV]        (STAGE=simulate by default)
# Each run writes outputs/<sweep name>-<hash of its overrides>/, so runs never overwrite each
# other, and `adeptsim collect` gathers their --json metrics into one row per run.
set -euo pipefail
base=${1:-cases/thesis/set1.yaml}
csv=${2:-outputs/sweep_payload_cycle_time.csv}
stage=${STAGE:-simulate}
# The adeptsim command (cases/find_adeptsim.sh): $ADEPTSIM, else this clone's .venv, else PATH.
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
source "$(dirname "${BASH_SOURCE[0]}")/find_adeptsim.sh"
sweep=sweep-payload-tf          # name of this sweep's output folders

for payload in 0.1 1.0 2.0 4.0 6.0; do
  for tf in 0.30 0.36 0.43; do
    "$adeptsim" "$stage" "$base" --set name=$sweep --set payload=$payload --set profile.cycle_time=$tf --json
  done
done
"$adeptsim" collect outputs/$sweep-*/"$stage".h5 --csv "$csv"
echo "wrote $csv"
