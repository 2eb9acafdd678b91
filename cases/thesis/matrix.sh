#!/usr/bin/env bash
# Run one stage over the thesis matrix of a base case with --set overrides (no copied files).
#   cases/thesis/matrix.sh STAGE CASE [extra adeptsim options...]
# Paths:    lame, clothoid, polar (d = e = 25 mm); for set4.yaml: lame, clothoid, lame_ext, clothoid_ext
# Profiles: poly7, bangbang, trapezoid tau = 1/4, trapezoid tau = 1/8
# Each run prints one JSON line (--json) prefixed by its path and profile labels.
set -euo pipefail
stage=${1:?usage: matrix.sh STAGE CASE [options]}; case_file=${2:?usage: matrix.sh STAGE CASE [options]}; shift 2
# The adeptsim command (cases/find_adeptsim.sh): $ADEPTSIM, else this clone's .venv, else PATH.
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
source "$(dirname "${BASH_SOURCE[0]}")/../find_adeptsim.sh"

declare -A PATHS=(
  [lame]="--set path.blend.type=lame --set path.blend.d=0.025 --set path.blend.e=0.025"
  [clothoid]="--set path.blend.type=clothoid --set path.blend.d=0.025 --set path.blend.e=0.025"
  [polar]="--set path.blend.type=polar --set path.blend.d=0.025 --set path.blend.e=0.025"
  [lame_ext]="--set path.blend.type=lame --set path.blend.d=0.025 --set path.blend.e=0.175"
  [clothoid_ext]="--set path.blend.type=clothoid --set path.blend.d=0.025 --set path.blend.e=0.044"
)
declare -A PROFILES=(
  [poly7]="--set profile.law=poly7"
  [bangbang]="--set profile.law=bangbang"
  [trapezoid_1_4]="--set profile.law=trapezoid --set profile.accel_fraction=0.25"
  [trapezoid_1_8]="--set profile.law=trapezoid --set profile.accel_fraction=0.125"
)
if [[ $(basename "$case_file") == set4.yaml ]]; then
  path_names=(lame clothoid lame_ext clothoid_ext)
else
  path_names=(lame clothoid polar)
fi
for p in "${path_names[@]}"; do
  for m in poly7 bangbang trapezoid_1_4 trapezoid_1_8; do
    # shellcheck disable=SC2086
    out=$("$adeptsim" "$stage" "$case_file" ${PATHS[$p]} ${PROFILES[$m]} --json "$@")
    echo "$p $m $out"
  done
done
