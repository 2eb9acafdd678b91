# Sourced by the scripts in cases/: sets $adeptsim to the adeptsim command, $ADEPTSIM if set,
# else the .venv of the clone at $repo (made by `make demo` or `make test`), else adeptsim on
# PATH; no venv needs to be activated.  The caller sets $repo (the clone's top folder).
if [[ -z ${ADEPTSIM:-} ]]; then
  if [[ -x $repo/.venv/bin/adeptsim ]]; then ADEPTSIM=$repo/.venv/bin/adeptsim
  elif command -v adeptsim >/dev/null 2>&1; then ADEPTSIM=adeptsim
  else echo "adeptsim not found: run 'make demo' in $repo (creates .venv) or set ADEPTSIM" >&2; exit 127
  fi
fi
adeptsim=$ADEPTSIM
[[ $adeptsim == */* ]] && adeptsim=$(cd "$(dirname "$adeptsim")" && pwd)/$(basename "$adeptsim")
