#!/usr/bin/env bash
# `make demo`: the main job on a thesis case, with a short human-readable summary.
set -euo pipefail
ADEPTSIM=${1:-${ADEPTSIM:-}}
# The adeptsim command (cases/find_adeptsim.sh): $ADEPTSIM, else this clone's .venv, else PATH.
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
source "$(dirname "${BASH_SOURCE[0]}")/find_adeptsim.sh"
py=$(dirname "$(command -v "$adeptsim")")/python
cd "$repo"
mkdir -p outputs
case_file=cases/thesis/set1.yaml
echo "== adeptsim simulate $case_file (simulation set 1: 0.1 kg, t_f = 0.3 s, Lame blend, 7th-degree law)"
start=$(date +%s.%N)
"$adeptsim" simulate "$case_file" --json > outputs/demo-set1.json
"$adeptsim" simulate "$case_file" --set simulation.damping_ratio=0.02 --json > outputs/demo-set1-damped.json
end=$(date +%s.%N)
"$py" - outputs/demo-set1.json outputs/demo-set1-damped.json "$start" "$end" <<'PY'
import json, sys
m, d = (json.load(open(f)) for f in sys.argv[1:3])
t0, t1 = float(sys.argv[3]), float(sys.argv[4])
def settle(r):
    x = r["settling_time_s"]
    if x is None:
        return "not within the 0.2 s window"
    return ("inside the band from t_f on" if x == 0 else f"{1e3 * x:.1f} ms after t_f") + \
        f" (residual {1e6 * r['residual_vibration_m']:.1f} um)"
print(f"peak torque (left, right)        {m['max_torque_nm'][0]:7.2f} {m['max_torque_nm'][1]:7.2f} N m")
print(f"peak elastic deflection max|q_e| {1e6 * m['max_deflection_m']:7.2f} um")
print(f"peak end-effector error          {1e6 * m['max_position_error_m']:7.2f} um")
print(f"RMS acceleration error (eq. 4.1) {m['rms_accel_error_m_s2']:7.2f} m/s^2")
print(f"peak speed actual / desired      {m['max_speed_m_s']:7.3f} / {m['max_speed_desired_m_s']:.3f} m/s")
print(f"peak accel actual / desired      {m['max_accel_m_s2']:7.1f} / {m['max_accel_desired_m_s2']:.1f} m/s^2")
print(f"residual vibration after t_f     {1e6 * m['residual_vibration_m']:7.2f} um (static sag {1e6 * m['static_offset_m']:.2f} um)")
print(f"settling to 10 um, no damping    {settle(m)}")
print(f"settling to 10 um, 2 % damping   {settle(d)}")
print(f"spectrum peaks of q_e            {', '.join(f'{f:.0f}' for f in m['psd_peaks_hz'][:4])} Hz")
print(f"{m['n_steps']} time steps of {1e6 * m['dt_s']:.0f} us; both runs (with upstream stages) took {t1 - t0:.1f} s")
PY
echo "== figure of the run (torques, end-effector error, settling, elastic coordinates, spectrum):"
"$adeptsim" plot outputs/set1/simulate.h5 | sed 's/^wrote //'
echo "== artefacts: outputs/set1/ (path, profile, ik, simulate .h5), JSON in outputs/demo-set1*.json"
echo "   draw any of them with: $adeptsim plot outputs/set1/<stage>.h5"
