"""The linear analysis of the sampled loop (python-control) against the modal model and the
nonlinear direct model.

* the plant's elastic modes are those of the modal model (eq. 2.98, locked actuators): with a
  rotor so heavy that the joints stand still, the plant's poles are the locked frequencies;
* where the analysis finds negative margins and unstable closed-loop poles (a long delay, a
  slow servo for the bandwidth), the closed-loop cycle diverges; with margins above 6 dB and
  30 degrees it stays bounded;
* its step response at a pose agrees with a small-motion closed-loop simulation of the direct
  model at that pose.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from adeptsim.binding import build_law, build_path
from adeptsim.control import ServoLoop, linear, make_controller, track
from adeptsim.control.track import pose_step_response
from adeptsim.dynamics.simulate import rigid_motion, simulate_cycle
from adeptsim.model import modal
from adeptsim.spec import load_case
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
Z = 0.02          # modal damping ratio of these checks


@lru_cache(maxsize=None)
def _case(name="set1"):
    case = load_case(CASES / f"{name}.yaml", [])
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    robot = case.robot.to_core()
    ref = simulate_cycle(robot, traj, payload=case.payload, gravity=case.gravity, damping_ratio=Z)
    return case, robot, traj, ref


def _pick(robot, case):
    X0 = np.asarray(case.path.pick, dtype=float)
    return rigid_motion(robot, np.zeros(2), np.array([X0, X0]), np.zeros((2, 2)), np.zeros((2, 2)))["q_a"][0]


def test_the_plant_carries_the_modes_of_the_modal_model():
    case, robot, _, _ = _case()
    q0 = _pick(robot, case)
    f_locked = modal.frequencies(robot, np.asarray(case.path.pick), payload=case.payload)
    P = linear.plant(robot, q0, payload=case.payload, gravity=case.gravity)
    assert np.allclose(P.frequencies_hz, f_locked, rtol=1e-10)
    assert np.allclose(np.diag(P.K)[2:], (2 * np.pi * f_locked) ** 2, rtol=1e-9)
    # a rotor 1e6 times the link inertia locks the joints: the plant's vibration poles are the
    # locked-actuator frequencies; with no rotor they are not (the joints take part)
    heavy = linear.plant(robot, q0, payload=case.payload, gravity=case.gravity, rotor_inertia=(1e5, 1e5))
    w = np.sort(np.abs(np.asarray(heavy.system.poles()).imag))[::2] / (2 * np.pi)
    assert np.allclose(w[-f_locked.size:], np.sort(f_locked), rtol=1e-4)
    free = np.sort(np.abs(np.asarray(P.system.poles()).imag))[::2] / (2 * np.pi)
    assert abs(free[-f_locked.size] / np.sort(f_locked)[0] - 1) > 0.5
    assert np.allclose(P.X, case.path.pick, atol=1e-12)


@pytest.mark.parametrize("bw, rate, delay", [(20.0, 1000.0, 0), (50.0, 4000.0, 3)])
def test_negative_margins_predict_the_divergence_of_the_cycle(bw, rate, delay):
    case, robot, traj, ref = _case()
    pd = make_controller("pd", bandwidth_hz=bw)
    loop = ServoLoop(rate_hz=rate, delay=delay, rotor_inertia=(0.01, 0.01))
    a = linear.analyse(robot, _pick(robot, case), pd, loop, payload=case.payload, gravity=case.gravity,
                       damping_ratio=Z)
    assert not a.stable and a.spectral_radius > 1.0
    assert np.min(a.gain_margin_db) < 0.0 or np.min(a.phase_margin_deg) < 0.0
    r = track(robot, traj, pd, loop, payload=case.payload, gravity=case.gravity, reference=ref, damping_ratio=Z,
              feedforward="rigid")
    assert not r.stable and r.status == "diverged"


@pytest.mark.parametrize("kind", ["pd", "computed_torque"])
def test_margins_above_6_db_and_30_degrees_keep_the_cycle_bounded(kind):
    """(A PID on the joints' double integrators is conditionally stable: its phase is below -180
    degrees at low frequency, and its classical gain margin is the lower one, about 0 dB.)"""
    case, robot, traj, ref = _case()
    ctl = make_controller(kind, bandwidth_hz=5.0)
    loop = ServoLoop(rate_hz=2000.0, rotor_inertia=(0.05, 0.05))
    a = linear.analyse(robot, _pick(robot, case), ctl, loop, payload=case.payload, gravity=case.gravity,
                       damping_ratio=Z)
    assert a.stable
    assert np.all(a.gain_margin_db > 6.0) and np.all(a.phase_margin_deg > 30.0)
    r = track(robot, traj, ctl, loop, payload=case.payload, gravity=case.gravity, reference=ref, damping_ratio=Z,
              feedforward="rigid")
    assert r.stable
    assert max(r.metrics["max_tracking_error_rad"]) < 5e-3
    # and bounded in the hold window: the error at the end is far below its peak
    assert np.max(np.abs(r.tracking_error[-200:])) < 0.05 * max(r.metrics["max_tracking_error_rad"])


@pytest.mark.parametrize("kind, motor", [("pd", 0), ("pid", 1), ("computed_torque", 0)])
def test_linear_step_response_agrees_with_the_direct_model_at_the_pose(kind, motor):
    case, robot, _, _ = _case()
    q0 = _pick(robot, case)
    ctl = make_controller(kind, bandwidth_hz=10.0)
    loop = ServoLoop(rate_hz=2000.0, delay=1, rotor_inertia=(0.05, 0.05))
    a = linear.analyse(robot, q0, ctl, loop, payload=case.payload, gravity=case.gravity, damping_ratio=Z)
    amp = 1e-5
    t, q, X = pose_step_response(robot, q0, ctl, loop, payload=case.payload, gravity=case.gravity, motor=motor,
                                 amplitude=amp, start=5, duration=0.2, damping_ratio=Z)
    tl, ql, Xl = a.step(motor, t.size, amplitude=amp, start=5)
    assert np.allclose(t, tl)
    assert np.max(np.abs(q - ql)) < 0.02 * amp
    assert np.max(np.abs(X - Xl)) < 0.02 * np.max(np.abs(Xl))
    # the response is a real one: it reaches the step and moves the end effector
    assert abs(q[-1, motor] - amp) < 0.05 * amp and np.max(np.abs(q[:, motor])) > 0.9 * amp
    assert np.max(np.linalg.norm(X, axis=1)) > 1e-6
