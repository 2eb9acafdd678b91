"""The engine against the metrics it gave before its rewrite (issue: engine speed).

REGRESSION VALUES: ``tests/data/simulate_regression.json`` holds the metrics of the 44
simulations of chapter-4 sets 1-4 computed by the engine of the commit named in the file (the
engine that ``tests/test_dynamics.py`` checks against physical invariants and that was
cross-checked against an independent FE model).  They are not independent references: this
test only guards that a faster engine computes the same model.  Tolerance 1e-6 relative (with
an absolute floor of 1e-6 of the largest value of a metric across the runs, for components
that are near zero).  Regenerate only on purpose, with ``tests/data/record_simulate_regression.py``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
DATA = json.loads((HERE / "data" / "simulate_regression.json").read_text())
CASES = HERE.parent / "cases" / "thesis"


def _prepare(name, overrides):
    from adeptsim.spec import load_case
    from adeptsim.binding import build_law, build_path
    from adeptsim.trajectory import sample_trajectory

    case = load_case(CASES / f"{name}.yaml", overrides)
    return case, sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)


def _simulate(case, traj):
    from adeptsim.dynamics.simulate import simulate_cycle

    return simulate_cycle(case.robot.to_core(), traj, payload=case.payload, gravity=case.gravity,
                          hold_time=case.simulation.hold_time, damping_ratio=case.simulation.damping_ratio,
                          settle_band=case.simulation.settle_band)

RTOL = 1e-6


def _scale(key):
    vals = []
    for run in DATA["runs"]:
        v = np.atleast_1d(np.asarray(run["metrics"][key], dtype=float))
        vals.extend(abs(x) for x in v if math.isfinite(x))
    return max(vals) if vals else 0.0


SCALES = {k: _scale(k) for k in DATA["runs"][0]["metrics"]}


def _close(key, got, want):
    g = np.atleast_1d(np.asarray(got, dtype=float))
    w = np.atleast_1d(np.asarray(want, dtype=float))
    if key == "psd_peaks_hz":
        return g.shape == w.shape and np.allclose(g, w, rtol=RTOL, atol=1e-9)
    if g.shape != w.shape:
        return False
    fin = np.isfinite(w)
    if not np.array_equal(fin, np.isfinite(g)) or not np.array_equal(g[~fin], w[~fin]):
        return False
    return bool(np.all(np.abs(g[fin] - w[fin]) <= RTOL * np.maximum(np.abs(w[fin]), SCALES[key])))


@pytest.mark.parametrize("index", range(len(DATA["runs"])),
                         ids=[f"{r['case']}-{'-'.join(o.split('=')[1] for o in r['overrides'][:1] + r['overrides'][3:])}"
                              for r in DATA["runs"]])
def test_metrics_equal_the_recorded_engine(index):
    run = DATA["runs"][index]
    res = _simulate(*_prepare(run["case"], run["overrides"]))
    bad = {k: (res.metrics[k], want) for k, want in run["metrics"].items() if not _close(k, res.metrics[k], want)}
    assert not bad, bad
