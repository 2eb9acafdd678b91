"""The runs of the report section "Time-optimal on the elastic robot" of the session's thesis
reproduction (sets 1-3 under the motors their thesis trajectory needs; see
:func:`adeptsim.study.reproduce.elastic_runs`), one test per run.

They are most of the cost of ``adeptsim reproduce`` (set 3's elastic_optimal alone about a
minute), so they run under ``make test-slow``, each once per session into the session's store
(conftest.py, ``thesis_run``).  Each is checked against the invariants of the section's laws under the same limits: no law is
faster than TOPP-RA on the rigid model (time_optimal, the rigid bound); elastic_optimal's
rigid bound is that same law, and the full elastic model meets the motor limit and is inside
the settling band at t_f.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from conftest import elastic_robot_runs, thesis_run

# not the reproduction's group: these may run on the other worker (see above)
# the 12 runs of the section cost most of a reproduction (set 3 elastic_optimal alone ~60 s): test-slow
pytestmark = [pytest.mark.xdist_group("thesis_elastic_runs"), pytest.mark.slow]

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
RUNS = elastic_robot_runs()


def _stored(out: Path, index: int):
    """The run's simulate artefact in the store (by its identity) and its case."""
    from adeptsim.artifacts import read_artifact
    from adeptsim.pipeline import identity, store_path
    from adeptsim.study.reproduce import thesis_runs
    from adeptsim.spec import load_case

    run = thesis_runs()[index]
    case = load_case(CASES / run.case, run.overrides)
    art = read_artifact(store_path(out / "artefacts", run.stage, identity(run.stage, case)), run.stage)
    return run, case, art


def _time_optimal_of_the_set(tmp_path_factory, run) -> float:
    """The cycle time of the set's time_optimal run (the rigid bound under the set's limits)."""
    from adeptsim.study.reproduce import thesis_runs

    index = next(i for i in RUNS if thesis_runs()[i].label == run.label.split(":")[0] + ": time_optimal")
    _, _, art = _stored(thesis_run(tmp_path_factory, index), index)
    return art.json["cycle_time_s"]


def _labels() -> list[str]:
    from adeptsim.study.reproduce import thesis_runs

    runs = thesis_runs()
    return [runs[i].label.replace(" elastic robot: ", ":").replace(" + ", "+") for i in RUNS]


def test_the_section_has_four_runs_per_set():
    assert len(RUNS) == 12


@pytest.mark.parametrize("index", RUNS, ids=_labels())
def test_elastic_robot_run(tmp_path_factory, index):
    out = thesis_run(tmp_path_factory, index)
    run, case, art = _stored(out, index)
    j = art.json
    t_f = j["cycle_time_s"]
    assert math.isfinite(t_f) and t_f > 0.0
    rigid_bound = _time_optimal_of_the_set(tmp_path_factory, run)
    assert t_f >= rigid_bound * (1 - 1e-9), (t_f, rigid_bound)   # TOPP-RA on the rigid model is the fastest
    if case.profile.law == "elastic_optimal":
        from adeptsim.artifacts import read_artifact
        from adeptsim.pipeline import store_path

        prof = read_artifact(store_path(out / "artefacts", "profile", art.upstream["profile"]), "profile")
        assert math.isclose(prof.json["rigid_bound_s"], rigid_bound, rel_tol=1e-9)   # the same TOPP-RA law
        limit = max(case.robot.motors.max_torque)
        assert max(j["max_torque_nm"]) <= limit * (1 + 1e-3), (j["max_torque_nm"], limit)
        assert j["settling_time_s"] == 0.0 and j["residual_vibration_m"] < case.simulation.settle_band
