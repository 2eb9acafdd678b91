"""The jerk-limited law (Ruckig, issue 10): limits, duration, the jerk time of one modal period."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adeptsim.errors import InputError
from adeptsim.model.modal import frequencies
from adeptsim.spec import load_case
from adeptsim.stages.common import build_law, build_path

SET2 = "cases/thesis/set2.yaml"


def _law(*sets):
    case = load_case(SET2, ["profile.law=jerk_limited", *sets])
    path = build_path(case.path)
    return case, path, build_law(case, path)


def test_limits_hold_and_cycle_time_is_the_minimum_duration():
    case, path, law = _law("profile.max_speed=2.0", "profile.max_accel=30", "profile.max_jerk=3000")
    assert math.isclose(law.duration, 0.43, rel_tol=1e-9)  # feasible faster: stretched to t_f
    T, L = law.duration, path.length
    eta = np.linspace(0, 1, 20001)
    s, s1, s2, s3 = law.evaluate(eta)
    assert abs(s[-1] - 1.0) < 1e-12 and abs(s1[-1]) < 1e-9 and abs(s2[-1]) < 1e-6
    assert np.max(L * s1 / T) <= 2.0 * (1 + 1e-9)
    assert np.max(np.abs(L * s2 / T**2)) <= 30 * (1 + 1e-9)
    assert np.max(np.abs(L * s3 / T**3)) <= 3000 * (1 + 1e-9)
    assert np.all(np.diff(s) >= -1e-15)


def test_slow_limits_lengthen_the_cycle():
    _, path, law = _law("profile.max_speed=0.5", "profile.max_accel=30", "profile.max_jerk=3000")
    assert law.duration > path.length / 0.5  # cannot be faster than cruising at the limit


def test_jerk_time_auto_is_one_period_of_mode_1():
    case, path, law = _law("profile.max_speed=2.0", "profile.max_accel=30", "profile.jerk_time=auto")
    f1 = frequencies(case.robot.to_core(), np.array(case.path.pick), case.payload, 1)[0]
    assert math.isclose(law.max_jerk, 30 * f1, rel_tol=1e-12)


def test_needs_its_limits():
    with pytest.raises(InputError) as exc:
        _law("profile.max_speed=2.0", "profile.max_accel=30")
    assert exc.value.field == "profile.max_jerk"
