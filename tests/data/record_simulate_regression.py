"""Record the metrics of the 44 chapter-4 simulations (sets 1-4) as regression values.

Run once, before a change of the engine, with ``.venv/bin/python tests/data/record_simulate_regression.py``;
it writes ``tests/data/simulate_regression.json``.  ``tests/test_engine_regression.py`` then
holds every later engine to these values (1e-6 relative).  These are *regression* values:
the output of the engine of commit 9ae44e1 (the one checked against the physical invariants of
``tests/test_dynamics.py`` and the independent FE model), not independent references.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "bench"))

from bench_simulate import _prepare, _simulate, matrix  # noqa: E402

KEYS = ["max_torque_nm", "rms_accel_error_m_s2", "max_deflection_m", "max_position_error_m",
        "terminal_position_error_m", "terminal_velocity_error_m_s", "terminal_accel_error_m_s2",
        "residual_position_m", "residual_velocity_m_s", "residual_accel_m_s2", "static_offset_m",
        "residual_vibration_m", "settling_time_s", "max_speed_m_s", "max_accel_m_s2",
        "max_speed_desired_m_s", "max_accel_desired_m_s2", "psd_peaks_hz", "n_steps", "dt_s"]


def main() -> None:
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                            cwd=HERE).stdout.strip()
    runs = []
    for name, overrides in matrix():
        res = _simulate(*_prepare(name, overrides))
        runs.append({"case": name, "overrides": overrides,
                     "metrics": {k: res.metrics[k] for k in KEYS}})
        print(name, overrides[-1], res.metrics["max_torque_nm"], file=sys.stderr)
    out = {"recorded_with_commit": commit, "kind": "regression values (engine output, not references)",
           "runs": runs}
    (HERE / "simulate_regression.json").write_text(json.dumps(out, indent=1, default=float) + "\n")


if __name__ == "__main__":
    main()
