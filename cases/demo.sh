#!/usr/bin/env bash
# `make demo`: run the main job on a thesis case and say where the artefacts are.
set -euo pipefail
adeptsim=${1:-adeptsim}
case_file=cases/thesis/set1.yaml
echo "== adeptsim demo on $case_file (simulation set 1: 0.1 kg, t_f = 0.3 s, Lame blend, 7th-degree law)"
"$adeptsim" path "$case_file"
"$adeptsim" profile "$case_file"
echo "== artefacts:"
ls -l outputs/set1/
