"""The jerk-limited law (Ruckig, issue 10): limits, duration, the jerk time of one modal period."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adeptsim.errors import InputError
from adeptsim.model.modal import frequencies
from adeptsim.spec import load_case
from adeptsim.binding import build_law, build_path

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
    assert exc.value.field == "max_jerk"


def _jerk_phases(law):
    """Durations [s] of the pieces of nonzero jerk and the peak acceleration, speed [m/s^2, m/s]
    measured from the law's pieces (breakpoints and s''')."""
    T, L = law.duration, law.length
    edges = np.concatenate([[0.0], law.breakpoints, [1.0]])
    mids = 0.5 * (edges[1:] + edges[:-1])
    jerk = np.array([law.evaluate([m], piece=k)[3][0] for k, m in enumerate(mids)]) * L / T**3
    eta = np.union1d(np.linspace(0, 1, 40001), edges)  # the peaks of s'' are at breakpoints
    _, s1, s2, _ = law.evaluate(eta)
    return np.diff(edges)[np.abs(jerk) > 1e-9] * T, np.max(np.abs(s2)) * L / T**2, np.max(s1) * L / T


@pytest.mark.parametrize("sets, regime", [
    (["profile.max_speed=2.0", "profile.max_accel=30"], "max_accel reached"),
    (["profile.max_speed=2.0", "profile.max_accel=100"], "stretched to t_f: max_accel not reached"),
    (["profile.max_speed=2.0", "profile.max_accel=60"], "stretched to t_f: max_accel nearly reached"),
    (["profile.max_speed=0.8", "profile.max_accel=100", "profile.cycle_time=0.2"], "max_speed reached first"),
])
def test_jerk_time_auto_ramps_last_one_period_whichever_limit_is_active(sets, regime):
    """Every jerk phase lasts 1/f_1 (before the fix: 12.7 ms and 16.6 ms against the 17.0 ms
    period with max_accel = 100 and 60, 11.7 ms with the speed limit)."""
    case, path, law = _law(*sets, "profile.jerk_time=auto")
    f1 = frequencies(case.robot.to_core(), np.array(case.path.pick), case.payload, 1)[0]
    ramps, a_peak, v_peak = _jerk_phases(law)
    assert ramps.size == 4, regime
    np.testing.assert_allclose(ramps, 1.0 / f1, rtol=1e-9, err_msg=regime)
    assert a_peak <= case.profile.max_accel * (1 + 1e-9) and v_peak <= case.profile.max_speed * (1 + 1e-9)
    assert math.isclose(law.max_jerk * ramps[0], a_peak, rel_tol=1e-6)  # a ramp of jerk j to a_peak lasts a_peak / j
    if regime.startswith("stretched"):
        assert math.isclose(law.duration, case.profile.cycle_time, rel_tol=1e-9) and a_peak < case.profile.max_accel


def test_explicit_jerk_time_is_the_ramp_duration():
    _, _, law = _law("profile.max_speed=2.0", "profile.max_accel=100", "profile.jerk_time=0.01")
    ramps, a_peak, _ = _jerk_phases(law)
    assert a_peak < 99.0  # the acceleration limit is not reached
    np.testing.assert_allclose(ramps, 0.01, rtol=1e-9)
