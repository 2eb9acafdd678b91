"""The engine against the metrics it gave before its rewrite (issue: engine speed).

REGRESSION VALUES: ``tests/data/simulate_regression.json`` holds the metrics of the 44
simulations of chapter-4 sets 1-4 computed by the engine of the commit named in the file (the
engine that ``tests/test_dynamics.py`` checks against physical invariants and that was
cross-checked against an independent FE model).  They are not independent references: this
test only guards that a faster engine computes the same model.  Tolerance 1e-6 relative (with
an absolute floor of 1e-6 of the largest value of a metric across the runs, for components
that are near zero).  Regenerate only on purpose, with ``tests/data/record_simulate_regression.py``.

The 44 runs are the chapter-4 simulations of ``adeptsim reproduce``: they are read from the
session's one reproduction (the fixture ``thesis_simulations`` of conftest.py, the pipeline's
simulate stage, whose JSON holds a non-finite value as null), not computed a second time.  One
run per set is also computed here by the engine directly (``simulate_cycle`` on the sampled
trajectory, as the values were recorded): equal to the recorded values with their exact
non-finite values (``inf`` where a run does not settle), and to the artefact's to the digit.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

# the readers of the session's one reproduction run on one xdist worker (conftest.py)
pytestmark = pytest.mark.xdist_group("thesis_reproduction")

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


def _stored_metrics(out: Path, run: dict) -> dict:
    """The JSON of the stored simulate artefact of the run (by its identity)."""
    from adeptsim.artifacts import read_artifact
    from adeptsim.pipeline import identity, store_path
    from adeptsim.spec import load_case

    case = load_case(CASES / f"{run['case']}.yaml", run["overrides"])
    return read_artifact(store_path(out / "artefacts", "simulate", identity("simulate", case)), "simulate").json


def _close_stored(key, got, want) -> bool:
    """``got`` (artefact JSON) against the recorded ``want``: null exactly where non-finite."""
    g, w = np.atleast_1d(np.asarray(got, dtype=object)), np.atleast_1d(np.asarray(want, dtype=float))
    if g.shape != w.shape:
        return False
    nulls = np.array([x is None for x in g])
    if not np.array_equal(nulls, ~np.isfinite(w)):
        return False
    return _close(key, np.where(nulls, w, g).astype(float), w)


IDS = [f"{r['case']}-{'-'.join(o.split('=')[1] for o in r['overrides'][:1] + r['overrides'][3:])}"
       for r in DATA["runs"]]


@pytest.mark.parametrize("index", range(len(DATA["runs"])), ids=IDS)
def test_metrics_equal_the_recorded_engine(index, thesis_simulations):
    run = DATA["runs"][index]
    got = _stored_metrics(thesis_simulations, run)
    bad = {k: (got[k], want) for k, want in run["metrics"].items() if not _close_stored(k, got[k], want)}
    assert not bad, bad


#: one run per set computed directly: the first of each set in the file (Lamé path, poly7)
DIRECT = [next(i for i, r in enumerate(DATA["runs"]) if r["case"] == s) for s in ("set1", "set2", "set3", "set4")]


@pytest.mark.parametrize("index", DIRECT, ids=[IDS[i] for i in DIRECT])
def test_direct_engine_equals_the_recorded_engine_and_the_stored_run(index, thesis_simulations):
    from adeptsim.artifacts import jsonable

    run = DATA["runs"][index]
    res = _simulate(*_prepare(run["case"], run["overrides"]))
    bad = {k: (res.metrics[k], want) for k, want in run["metrics"].items() if not _close(k, res.metrics[k], want)}
    assert not bad, bad
    stored = _stored_metrics(thesis_simulations, run)
    assert {k: jsonable(res.metrics[k]) for k in run["metrics"]} == {k: stored[k] for k in run["metrics"]}
