"""``time_optimal`` with ``max_jerk`` (TOPP-RA re-timed by a moving average) and the motor limits
of a shaped ``time_optimal``, judged by independent numbers: the jerk by finite differences of
the sampled law, the rigid torque by :func:`adeptsim.dynamics.rigid.rigid_inverse_dynamics` on
the law's samples, the joint speed by the rigid kinematics, the elastic torque by the full
``adeptsim simulate``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adeptsim.dynamics.rigid import rigid_inverse_dynamics
from adeptsim.errors import InputError
from adeptsim.kinematics import joint_trajectory
from adeptsim.profile import TimeOptimal, get_shaper, shape_law
from adeptsim.spec import load_case
from adeptsim.binding import build_law, build_path, cycle_time_of, law_context
from adeptsim.stages.profile_stage import profile_summary
from adeptsim.trajectory import sample_trajectory

from cli_helpers import run

CASE = "cases/optimize/adept_6kg.yaml"
LIMIT = 63.0
MOTORS = "robot.motors={max_torque: [63, 63], max_speed: [30, 30]}"
#: A coarse TOPP-RA grid keeps the unit tests fast (the law's properties hold on any grid).
COARSE = 150


def _case(*sets):
    return load_case(CASE, ["profile.law=time_optimal", MOTORS, *sets])


@pytest.fixture(scope="module")
def ctx():
    case = _case()
    return case, law_context(case, build_path(case.path))


def _law(ctx, max_jerk=2000.0, grid=COARSE, **limits):
    case, c = ctx
    kw = dict(max_torque=(LIMIT, LIMIT), max_speed=(30.0, 30.0), max_accel=None)
    kw.update(limits)
    return TimeOptimal(c.path, c.robot, payload=c.payload, gravity=c.gravity, max_jerk=max_jerk, grid=grid, **kw)


def _rigid(case, path, law, rate=20000.0):
    """The sampled trajectory and its rigid torque (independent inverse dynamics)."""
    tr = sample_trajectory(path, law, cycle_time_of(case, law), rate)
    tau = rigid_inverse_dynamics(case.robot.to_core(), tr.position, tr.velocity, tr.acceleration,
                                 payload=case.payload, gravity=case.gravity)
    return tr, tau


def _fd_jerk(tr):
    dt = np.diff(tr.t)
    ok = dt > 1e-12
    return np.max(np.abs(np.diff(tr.sigma_ddot)[ok] / dt[ok]))


def test_the_jerk_is_bounded_by_max_jerk_and_reaches_it(ctx):
    case, c = ctx
    law = _law(ctx, 2000.0)
    tr, _ = _rigid(case, c.path, law)
    jerk = _fd_jerk(tr)
    assert jerk <= 2000.0 * (1 + 1e-6), jerk
    assert jerk >= 0.98 * 2000.0, jerk           # the narrowest box within the limit
    # the path acceleration is continuous: both one-sided limits agree at every breakpoint
    bp = law.breakpoints
    left = np.array([law.evaluate([e], piece=k)[2][0] for k, e in enumerate(bp)])
    right = np.array([law.evaluate([e], piece=k + 1)[2][0] for k, e in enumerate(bp)])
    assert np.max(np.abs(left - right)) <= 1e-9 * np.max(np.abs(left))
    # without max_jerk: jumps of the acceleration at every grid point (the comb of torque steps)
    plain = _law(ctx, None)
    assert _fd_jerk(_rigid(case, c.path, plain)[0]) > 50 * 2000.0


def test_rest_to_rest_and_duration(ctx):
    law = _law(ctx, 2000.0)
    s, s1, s2, s3 = law.evaluate(np.array([-0.1, 0.0, 1.0, 1.1]))
    assert s.tolist() == [0.0, 0.0, 1.0, 1.0]
    assert s1.tolist() == [0.0] * 4 and s2.tolist() == [0.0] * 4
    assert np.all(np.diff(law.evaluate(np.linspace(0, 1, 4001))[0]) >= -1e-15)  # monotone
    assert law.duration == pytest.approx(law.topp_duration + law.jerk_time, rel=1e-12)
    # the box width is at most (max - min path acceleration) / max_jerk of the TOPP-RA profile
    x = law.grid_sd**2
    u = (x[1:] - x[:-1]) / (2 * np.diff(law.grid_s)) * ctx[1].path.length
    assert 0 < law.jerk_time <= (u.max() - u.min()) / 2000.0 * (1 + 1e-12)


@pytest.mark.parametrize("jerk", [1000.0, 5000.0])
def test_the_rigid_torque_never_exceeds_the_limit_and_touches_it(ctx, jerk):
    case, c = ctx
    law = _law(ctx, jerk)
    for rate in (20000.0, 100000.0):  # the profile's grid and a finer one
        tr, tau = _rigid(case, c.path, law, rate)
        peak = np.max(np.abs(tau))
        assert peak <= LIMIT * (1 + 1e-9), (rate, peak)
        assert peak >= 0.99 * LIMIT, (rate, peak)
    # the law's own check (every piece end, 40 kHz, the path's joints) sees the supremum
    designed = np.array(law.design["designed_max_torque_nm"])
    assert np.all(designed >= np.max(np.abs(tau), axis=0) * (1 - 1e-8))
    assert designed == pytest.approx(np.max(np.abs(tau), axis=0), rel=1e-3)
    assert law.design["design_model"] == "rigid" and law.design["max_torque_limit_nm"] == [LIMIT, LIMIT]


def test_a_binding_speed_limit_is_kept(ctx):
    case, c = ctx
    law = _law(ctx, 2000.0, max_speed=(6.0, 6.0))
    tr, tau = _rigid(case, c.path, law)
    qd = np.abs(joint_trajectory(case.robot.to_core(), tr)["qd"][:, [0, 2]])
    assert np.max(qd) <= 6.0 * (1 + 1e-9) and np.max(qd) >= 0.99 * 6.0
    assert np.max(np.abs(tau)) <= LIMIT * (1 + 1e-9)


def test_the_case_key_builds_it_and_the_plain_law_is_unchanged():
    case = _case("profile.max_jerk=2000")
    path = build_path(case.path)
    law = build_law(case, path)
    assert isinstance(law, TimeOptimal) and law.max_jerk == 2000.0
    js = profile_summary(case, law, path, sample_trajectory(path, law, law.duration, case.sampling.rate))
    assert js["design_model"] == "rigid" and js["max_torque_limit_nm"] == [LIMIT, LIMIT]
    assert max(js["designed_max_torque_nm"]) <= LIMIT and js["max_jerk_m_s3"] == 2000.0
    assert js["cycle_time_s"] == law.duration
    # without max_jerk: TOPP-RA's own profile, as before the key existed
    plain = build_law(_case(), path)
    assert plain.max_jerk is None and plain.duration == pytest.approx(0.23192662776103157, rel=1e-12)
    assert plain.duration < law.duration
    with pytest.raises(InputError, match="max_jerk applies only"):
        load_case(CASE, ["profile.law=poly7", "profile.max_jerk=2000"])
    with pytest.raises(InputError):
        _law((case, law_context(case, path)), -1.0)


def _simulate(runner, *sets):
    res = run(runner, "simulate", CASE, "--set", "profile.law=time_optimal", "--set", MOTORS,
              "--set", "robot.youngs_modulus=1e13", "--set", "simulation.damping_ratio=0.05",
              "--set", "simulation.hold_time=0.05", *[a for s in sets for a in ("--set", s)], "--json")
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def test_the_elastic_torque_converges_to_the_limit_at_high_stiffness(workdir, runner):
    m = _simulate(runner, "profile.max_jerk=2000")
    assert m["torque_limit_nm"] == [LIMIT, LIMIT]
    assert m["torque_limit_ratio"] == pytest.approx(max(m["max_torque_nm"]) / LIMIT, rel=1e-12)
    assert abs(m["torque_limit_ratio"] - 1.0) <= 0.03, m["max_torque_nm"]
    assert m["design_model"] == "rigid" and max(m["designed_max_torque_nm"]) <= LIMIT


def test_without_max_jerk_the_elastic_torque_overshoots_even_at_high_stiffness(workdir, runner):
    m = _simulate(runner)
    assert m["torque_limit_ratio"] > 1.5, m["max_torque_nm"]  # the jumps of the acceleration
    assert max(m["designed_max_torque_nm"]) <= LIMIT * 1.01   # while the rigid law meets the limit


@pytest.mark.parametrize("space", ["path", "task"])
def test_a_shaped_time_optimal_law_meets_the_limit(space):
    shaper = f"profile.shaper={{type: zvd, modes: [1], frequency: [25.0], space: {space}}}"
    case = _case(shaper)
    path = build_path(case.path)
    law = build_law(case, path)
    tr, tau = _rigid(case, path, law)
    peak = np.max(np.abs(tau))
    assert peak <= LIMIT * (1 + 1e-9), peak
    assert peak >= 0.99 * LIMIT, peak
    assert law.design["limit_factor"][0] < 1.0  # the base law is slowed down for the shaper
    designed = np.array(law.design["designed_max_torque_nm"])  # the samples and the right limits
    assert np.all(designed >= np.max(np.abs(tau), axis=0)) and np.max(designed) <= LIMIT
    assert law.total == pytest.approx(law.base_duration + 1 / 25.0, rel=1e-9)
    # the same shaper on the law designed for the limit itself breaks it
    base = build_law(_case(), path)
    raw = shape_law(base, [get_shaper("zvd", 0.0)], duration=base.duration, fit="base", frequencies=[25.0],
                    space=space)
    assert np.max(np.abs(_rigid(case, path, raw)[1])) > 1.01 * LIMIT


def test_a_shaped_jerk_limited_time_optimal_law_meets_both_limits():
    case = _case("profile.max_jerk=2000", "profile.shaper={type: zv, modes: [1], frequency: [25.0], space: path}")
    path = build_path(case.path)
    law = build_law(case, path)
    tr, tau = _rigid(case, path, law)
    peak = np.max(np.abs(tau))
    assert 0.99 * LIMIT <= peak <= LIMIT * (1 + 1e-9), peak
    assert _fd_jerk(tr) <= 2000.0 * (1 + 1e-6)  # a convex combination of delayed copies
