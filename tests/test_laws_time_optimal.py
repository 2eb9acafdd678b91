"""The time-optimal law (TOPP-RA under motor limits, issue 10), judged by the independent rigid
inverse dynamics of the five-bar (adeptsim.dynamics.rigid), not by TOPP-RA's own constraints."""

from __future__ import annotations

import numpy as np
import pytest

from adeptsim.dynamics.rigid import rigid_inverse_dynamics
from adeptsim.errors import InputError
from adeptsim.kinematics import joint_trajectory
from adeptsim.spec import load_case
from adeptsim.binding import build_law, build_path, cycle_time_of
from adeptsim.trajectory import sample_trajectory

SET2 = "cases/thesis/set2.yaml"


def _law(*sets):
    case = load_case(SET2, ["profile.law=time_optimal", *sets])
    path = build_path(case.path)
    law = build_law(case, path)
    t_f = cycle_time_of(case, law)
    return case, path, law, sample_trajectory(path, law, t_f, case.sampling.rate)


def test_63_nm_touches_the_limit_and_beats_the_thesis_cycle_time():
    case, path, law, tr = _law("robot.motors={max_torque: [63, 63], max_speed: [50, 50]}")
    tau = rigid_inverse_dynamics(case.robot.to_core(), tr.position, tr.velocity, tr.acceleration,
                                 payload=case.payload, gravity=case.gravity)
    peak = np.max(np.abs(tau))
    assert peak <= 63.0 * 1.01, peak             # within 1 % of the limit ...
    assert peak >= 63.0 * 0.99, peak             # ... and touching it
    assert law.duration < 0.43                   # faster than the thesis's poly7 on set 2
    assert tr.t[-1] == law.duration and np.linalg.norm(tr.velocity[-1]) < 1e-12
    # time-optimal: the torque of one motor is at its limit most of the time (bang-bang structure)
    at_limit = np.mean(np.max(np.abs(tau), axis=1) > 0.97 * 63.0)
    assert at_limit > 0.5, at_limit


def test_speed_limit_binds():
    case, path, law, tr = _law("robot.motors={max_torque: [63, 63], max_speed: [6, 6]}")
    qd = joint_trajectory(case.robot.to_core(), tr)["qd"][:, [0, 2]]
    assert np.max(np.abs(qd)) <= 6.0 * 1.01 and np.max(np.abs(qd)) >= 6.0 * 0.99
    assert law.duration > _law("robot.motors={max_torque: [63, 63], max_speed: [50, 50]}")[2].duration


def test_infeasible_limits_are_refused():
    with pytest.raises(InputError) as exc:
        _law("robot.motors={max_torque: [1, 1], max_speed: [50, 50]}")
    assert exc.value.field == "motors.max_torque" and "no trajectory" in str(exc.value)


def test_needs_motors():
    """Refused by the schema, before any stage runs."""
    with pytest.raises(InputError) as exc:
        _law()
    assert "robot.motors: law 'time_optimal' needs robot.motors" in str(exc.value)


def test_time_optimal_law_can_be_shaped():
    """A shaper adds its duration to the law's own (the cycle time stays an output); the base law
    is re-designed so that the shaped law meets the torque limit (build_law)."""
    case, path, base, _ = _law("robot.motors={max_torque: [63, 63], max_speed: [50, 50]}")
    case, path, law, tr = _law("robot.motors={max_torque: [63, 63], max_speed: [50, 50]}",
                               "profile.shaper={type: zv, modes: [1], frequency: [50.0]}")
    g = law.design["limit_factor"][0]
    assert law.base.limit_factor[0] == g and law.base_duration == pytest.approx(
        base.with_limit_factor(g).duration, rel=1e-12)
    assert law.total == pytest.approx(law.base_duration + 0.01, rel=1e-9)
    tau = rigid_inverse_dynamics(case.robot.to_core(), tr.position, tr.velocity, tr.acceleration,
                                 payload=case.payload, gravity=case.gravity)
    assert 0.99 * 63.0 <= np.max(np.abs(tau)) <= 63.0 * (1 + 1e-9)
    assert tr.t[-1] == pytest.approx(law.total, rel=1e-12) and np.linalg.norm(tr.velocity[-1]) < 1e-9
