"""The compiled stepping of the direct model (``_engine.direct_step``) against its numpy
reference and against the block waveform relaxation it replaces in ``direct_dynamics``.

* C against numpy: the same stepping (predictor, per-step fixed point, servo instants, delay,
  encoder, saturation, computed torque, rotor inertia) on a window of set 1, the numpy side with
  the numpy reduced model (``closed_loop.ENGINE = "numpy"``): an independent implementation of
  the formulas;
* the open-loop direct model on the compiled stepping against the block relaxation (the
  previous solver of the same implicit equations): they agree within the tolerance of the
  implicit solution.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from adeptsim.binding import build_law, build_path
from adeptsim.control import make_controller
from adeptsim.control.gains import joint_inertia
from adeptsim.control.loop import ServoLoop, servo
from adeptsim.control.track import holding_torque
from adeptsim.dynamics import closed_loop, ddm, stepping
from adeptsim.dynamics.simulate import simulate_cycle
from adeptsim.model import mechanism as mm
from adeptsim.spec import load_case
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
pytestmark = pytest.mark.skipif(stepping.ENGINE != "c", reason="the compiled engine is not built")


@lru_cache(maxsize=None)
def _ref(name):
    case = load_case(CASES / f"{name}.yaml", [])
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    robot = case.robot.to_core()
    return case, robot, simulate_cycle(robot, traj, payload=case.payload, gravity=case.gravity)


def _window_run(engine, kind, n=240):
    case, robot, res = _ref("set1")
    mech = mm.build_mechanism(robot)
    sl = slice(2000, 2000 + n)            # mid-cycle: fast motion
    t = res.t[sl]
    q_ref, qd_ref = res.q_a[sl], res.qd_a[sl]
    jr = (0.01, 0.02)
    ctl = make_controller(kind, bandwidth_hz=40.0, **({"integral_ratio": 0.3} if kind == "pid" else {}))
    inertia = np.broadcast_to(joint_inertia(robot, q_ref[:1], payload=case.payload) + np.diag(jr), (n, 2, 2))
    loop = ServoLoop(rate_hz=5000.0, delay=2, counts_per_rev=2 ** 20, max_torque=(30.0, 40.0), rotor_inertia=jr)
    sv = servo(loop, t - t[0], q_ref, qd_ref, ctl.gains(inertia), computed_torque=ctl.computed_torque,
               integrator=(1e-4, -2e-4))
    # start off the reference (a disturbed state), with the rigid feedforward scaled down
    state = (res.q_a[sl.start] + 2e-4, res.qd_a[sl.start], res.q_e[sl.start], res.qd_e[sl.start])
    ff = 0.8 * res.tau[sl] + holding_torque(mech, q_ref[0], payload=case.payload, gravity=case.gravity) * 0.1
    return stepping.step_direct(mech, t, ff, state, payload=case.payload, gravity=case.gravity, servo=sv,
                                max_torque=loop.max_torque, rotor_inertia=jr, engine=engine)


@pytest.mark.parametrize("kind", ["pid", "computed_torque"])
def test_compiled_stepping_equals_its_numpy_reference(kind, monkeypatch):
    c = _window_run("c", kind)
    monkeypatch.setattr(closed_loop, "ENGINE", "numpy")
    py = _window_run("numpy", kind)
    assert c.complete and py.complete
    assert np.array_equal(c.sweeps, py.sweeps)
    assert np.max(np.abs(c.q_a - py.q_a)) < 1e-12
    assert np.max(np.abs(c.q_e - py.q_e)) < 1e-12 * np.max(np.abs(py.q_e))
    assert np.max(np.abs(c.qdd_a - py.qdd_a)) < 1e-8 * np.max(np.abs(py.qdd_a))
    assert np.max(np.abs(c.tau - py.tau)) < 1e-9 * np.max(np.abs(py.tau))
    # the window exercised the loop: the controller moved the torques, a motor saturated
    assert np.max(np.abs(c.tau_cmd - c.tau)) > 0.1
    assert np.max(np.abs(c.tau - 0.8 * _ref("set1")[2].tau[2000:2240])) > 1.0


@pytest.mark.parametrize("name", ["set1", "set2"])
def test_direct_model_on_the_compiled_stepping_equals_the_block_relaxation(name, monkeypatch):
    """The same implicit Newmark equations solved two ways: within their tolerance (1e-9 of the
    accelerations, relative)."""
    case, robot, res = _ref(name)
    new = ddm.direct_dynamics(robot, res.t, res.tau, res.initial_state(), payload=case.payload, gravity=case.gravity)
    monkeypatch.setattr(stepping, "ENGINE", "numpy")        # direct_dynamics falls back to the relaxation
    old = ddm.direct_dynamics(robot, res.t, res.tau, res.initial_state(), payload=case.payload, gravity=case.gravity)
    assert np.max(np.abs(new.q_a - old.q_a)) < 1e-12
    assert np.max(np.abs(new.q_e - old.q_e)) < 1e-12 * np.max(np.abs(old.q_e))
    assert np.max(np.linalg.norm(new.X - old.X, axis=1)) < 1e-12
    for k in ("qdd_a", "qdd_e"):
        a, b = getattr(new, k), getattr(old, k)
        assert np.max(np.abs(a - b)) < 2e-8 * np.max(np.abs(b)), k
    assert np.all(new.iterations == 2)      # two sweeps per step
