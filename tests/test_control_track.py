"""Closed-loop runs of a cycle (:func:`adeptsim.control.track`) against independent values.

* the elastic inverse model's torques as feedforward with a stable PD sampled at the
  simulation rate reproduce the perfect-controller run (``simulate_cycle``);
* with the rigid feedforward the tracking error and the residual vibration converge to the
  perfect controller's as the bandwidth grows;
* torque limits below what the trajectory needs: the run completes, saturates, tracks worse;
* a diverging loop is reported (``stable=False``), with finite arrays and no exception.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from adeptsim.binding import build_law, build_path
from adeptsim.control import ServoLoop, make_controller, track
from adeptsim.dynamics.simulate import simulate_cycle
from adeptsim.errors import InputError
from adeptsim.spec import load_case
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"


@lru_cache(maxsize=None)
def _ref(name: str, damping_ratio: float = 0.0):
    case = load_case(CASES / f"{name}.yaml", [])
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    robot = case.robot.to_core()
    return case, robot, traj, simulate_cycle(robot, traj, payload=case.payload, gravity=case.gravity,
                                             damping_ratio=damping_ratio)


def _track(name, controller, loop, damping_ratio=0.0, **kw):
    case, robot, traj, ref = _ref(name, damping_ratio)
    return track(robot, traj, controller, loop, payload=case.payload, gravity=case.gravity, reference=ref,
                 damping_ratio=damping_ratio, **kw), ref


def test_elastic_feedforward_and_a_stable_pd_reproduce_the_perfect_controller():
    pd = make_controller("pd", bandwidth_hz=30.0)
    loop = ServoLoop(rate_hz=20_000.0, rotor_inertia=(0.01, 0.01), hold_feedforward=False)
    r, ref = _track("set1", pd, loop, feedforward="elastic")
    assert r.stable and r.t.size == ref.t.size
    assert np.max(np.linalg.norm(r.X - ref.X_actual, axis=1)) < 1e-6
    assert np.max(np.abs(r.q_a - ref.q_a)) < 1e-6
    assert max(r.metrics["max_tracking_error_rad"]) < 1e-6
    assert r.metrics["residual_vibration_m"] == pytest.approx(ref.metrics["residual_vibration_m"], rel=1e-3)
    # the end effector did move (not a trivially small comparison), and the loop did the work:
    # the same feedforward without feedback drifts 20 times further
    assert np.max(np.linalg.norm(r.X - r.X[0], axis=1)) > 0.3
    open_loop, _ = _track("set1", make_controller("pd", kp=0.0, kd=0.0), loop, feedforward="elastic")
    assert max(open_loop.metrics["max_tracking_error_rad"]) > 20 * max(r.metrics["max_tracking_error_rad"])
    # the feedforward held with the feedback (zero-order hold, half a step late) is measurably worse
    held, _ = _track("set1", pd, ServoLoop(rate_hz=20_000.0, rotor_inertia=(0.01, 0.01)), feedforward="elastic")
    assert max(held.metrics["max_tracking_error_rad"]) > 1e-5


def test_rigid_feedforward_converges_to_the_perfect_controller_as_the_bandwidth_grows():
    """A stiff drive (rotor 1 kg m^2) sampled at 20 kHz: joint loops of 300, 1000 and 2000 Hz."""
    runs = [_track("set1", make_controller("pd", bandwidth_hz=f),
                   ServoLoop(rate_hz=20_000.0, rotor_inertia=(1.0, 1.0)), feedforward="rigid")[0]
            for f in (300.0, 1000.0, 2000.0)]
    ref = _ref("set1")[3]
    assert all(r.stable for r in runs)
    err = [max(r.metrics["max_tracking_error_rad"]) for r in runs]
    rms = [max(r.metrics["rms_tracking_error_rad"]) for r in runs]
    perfect = ref.metrics["residual_vibration_m"]
    gap = [abs(r.metrics["residual_vibration_m"] - perfect) for r in runs]
    dev = [np.max(np.linalg.norm(r.X - ref.X_actual, axis=1)) for r in runs]
    assert err[0] > err[1] > err[2] and rms[0] > rms[1] > rms[2]      # the perfect controller's is 0
    assert gap[0] > gap[1] > gap[2] and dev[0] > dev[1] > dev[2]
    assert gap[2] < 0.1 * perfect
    assert err[2] < 0.05 * err[0]
    # a soft loop lets the joints yield: far from the perfect controller's residual vibration
    assert gap[0] > 0.3 * perfect


def test_torque_limits_below_the_need_saturate_and_track_worse():
    loop_kw = dict(rate_hz=2000.0, rotor_inertia=(0.05, 0.05))
    pd = make_controller("pd", bandwidth_hz=10.0)
    free, ref = _track("set1", pd, ServoLoop(**loop_kw), damping_ratio=0.02, feedforward="rigid")
    need = np.asarray(free.metrics["max_torque_nm"])
    lim = 0.7 * need
    sat, _ = _track("set1", pd, ServoLoop(max_torque=tuple(lim), **loop_kw), damping_ratio=0.02, feedforward="rigid")
    assert free.stable and sat.stable and sat.t.size == ref.t.size
    assert free.metrics["saturated_fraction"] == [0.0, 0.0]
    frac = np.asarray(sat.metrics["saturated_fraction"])
    assert np.all(frac > 0.01) and np.all(frac < 0.5)
    assert np.all(np.abs(sat.tau) <= lim[None, :] * (1 + 1e-12))
    assert np.allclose(sat.metrics["max_torque_nm"], lim)
    assert np.all(np.asarray(sat.metrics["max_tracking_error_rad"])
                  > 5 * np.asarray(free.metrics["max_tracking_error_rad"]))
    # the fraction is the time the motors were asked for more than their limit
    asked = np.mean(np.abs(sat.tau_cmd) > lim[None, :], axis=0)
    assert np.allclose(frac, asked)


def test_a_diverging_loop_is_reported_without_nans_or_exception():
    """A 20 Hz PD sampled at 1 kHz on a light rotor: unstable (the linear analysis agrees,
    tests/test_control_linear.py)."""
    r, ref = _track("set1", make_controller("pd", bandwidth_hz=20.0),
                    ServoLoop(rate_hz=1000.0, rotor_inertia=(0.01, 0.01)), damping_ratio=0.02, feedforward="rigid")
    assert not r.stable and r.status == "diverged" and not r.metrics["stable"]
    assert 1 < r.t.size < ref.t.size
    for a in (r.q_a, r.q_e, r.tau, r.tau_cmd, r.X, r.tracking_error):
        assert np.all(np.isfinite(a))
    assert r.metrics["residual_vibration_m"] == float("inf") and r.metrics["settling_time_s"] == float("inf")
    assert all(np.isfinite(v) for k in ("max_tracking_error_rad", "max_torque_nm") for v in r.metrics[k])


@pytest.mark.parametrize("make, field", [
    (lambda: ServoLoop(rate_hz=3000.0), "rate_hz"),          # 1/3000 s is not a whole number of 50 us steps
    (lambda: ServoLoop(rate_hz=2000.0, delay=-1), "delay"),
    (lambda: ServoLoop(rate_hz=2000.0, max_torque=(1.0, 0.0)), "max_torque"),
    (lambda: ServoLoop(rate_hz=2000.0, rotor_inertia=(-1.0, 0.0)), "rotor_inertia"),
    (lambda: make_controller("lqr", bandwidth_hz=10.0), "controller"),
    (lambda: make_controller("pd", bandwidth_hz=10.0, kp=(1.0, 1.0), kd=(1.0, 1.0)), "bandwidth_hz"),
    (lambda: make_controller("pd", kp=(1.0, 1.0), kd=(1.0, 1.0), ki=(1.0, 1.0)), "ki"),
    (lambda: make_controller("pd", bandwidth_hz=-5.0), "bandwidth_hz"),
])
def test_bad_control_input_names_the_parameter(make, field):
    with pytest.raises(InputError) as exc:
        loop = make()
        if isinstance(loop, ServoLoop):
            _track("set1", make_controller("pd", bandwidth_hz=10.0), loop)
    assert exc.value.field == field
