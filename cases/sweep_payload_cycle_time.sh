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
# The adeptsim command: $ADEPTSIM if set, else this clone's .venv (made by `make demo` or
# `make test`), else adeptsim on PATH; no venv needs to be activated.
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [[ -z ${ADEPTSIM:-} ]]; then
  if [[ -x $repo/.venv/bin/adeptsim ]]; then ADEPTSIM=$repo/.venv/bin/adeptsim
  elif command -v adeptsim >/dev/null 2>&1; then ADEPTSIM=adeptsim
  else echo "adeptsim not found: run 'make demo' in $repo (creates .venv) or set ADEPTSIM" >&2; exit 127
  fi
fi
adeptsim=$ADEPTSIM
[[ $adeptsim == */* ]] && adeptsim=$(cd "$(dirname "$adeptsim")" && pwd)/$(basename "$adeptsim")
sweep=sweep-payload-tf          # name of this sweep's output folders

for payload in 0.1 1.0 2.0 4.0 6.0; do
  for tf in 0.30 0.36 0.43; do
    "$adeptsim" "$stage" "$base" --set name=$sweep --set payload=$payload --set profile.cycle_time=$tf --json
  done
done
"$adeptsim" collect outputs/$sweep-*/"$stage".h5 --csv "$csv"
echo "wrote $csv"
