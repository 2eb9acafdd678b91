"""The controllers' gains and the sampled loop's parts, against closed forms.

* the bandwidth design places the poles of the rigid joint loop (roots of its characteristic
  polynomial) at the asked frequency and damping; scheduled gains follow the rigid inertia
  along the path;
* servo instants fall on the integration nodes (the last node of a repeated time);
* an encoder of N counts per revolution leaves the joints within half a count of the reference
  at rest.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from adeptsim.binding import build_law, build_path
from adeptsim.control import ServoLoop, make_controller, servo_nodes, track
from adeptsim.control.gains import joint_inertia
from adeptsim.dynamics.simulate import simulate_cycle
from adeptsim.errors import InputError
from adeptsim.spec import load_case
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"


@lru_cache(maxsize=None)
def _ref():
    case = load_case(CASES / "set1.yaml", [])
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    robot = case.robot.to_core()
    return case, robot, traj, simulate_cycle(robot, traj, payload=case.payload, gravity=case.gravity)


@pytest.mark.parametrize("kind", ["pd", "pid"])
def test_the_bandwidth_design_places_the_rigid_loop_poles(kind):
    case, robot, _, ref = _ref()
    inertia = joint_inertia(robot, ref.q_a[:1], payload=case.payload)
    f, zeta, r = 25.0, 0.6, 0.3
    ctl = make_controller(kind, bandwidth_hz=f, damping_ratio=zeta, **({"integral_ratio": r} if kind == "pid" else {}))
    g = ctl.gains(inertia)[0]
    w = 2 * np.pi * f
    for i in range(2):
        m = inertia[0, i, i]
        poly = [m, g[1, i, i], g[0, i, i]] + ([g[2, i, i]] if kind == "pid" else [])
        roots = np.roots(poly)
        osc = roots[np.abs(roots.imag) > 0]
        assert np.allclose(np.abs(osc), w, rtol=1e-9)
        assert np.allclose(-osc.real / np.abs(osc), zeta, rtol=1e-9)
        if kind == "pid":
            real = roots[np.abs(roots.imag) == 0]
            assert np.allclose(real, -r * w, rtol=1e-9)
    assert np.all(g[:, 0, 1] == 0) and np.all(g[:, 1, 0] == 0)


def test_scheduled_gains_follow_the_rigid_inertia_along_the_path():
    case, robot, _, ref = _ref()
    q = ref.q_a[::500]
    inertia = joint_inertia(robot, q, payload=case.payload)
    w = 2 * np.pi * 20.0
    path = make_controller("pd", bandwidth_hz=20.0, schedule="path").gains(inertia)
    pose = make_controller("pd", bandwidth_hz=20.0).gains(inertia)
    for i in range(2):
        assert np.allclose(path[:, 0, i, i], inertia[:, i, i] * w * w, rtol=1e-12)
        assert np.allclose(pose[:, 0, i, i], inertia[0, i, i] * w * w, rtol=1e-12)
    # the inertia does change along the path (the check can fail)
    assert np.ptp(inertia[:, 0, 0]) > 0.05 * inertia[0, 0, 0]
    ct = make_controller("computed_torque", bandwidth_hz=20.0).gains(inertia)
    assert np.allclose(ct[:, 0], w * w * np.eye(2)) and np.allclose(ct[:, 1], 2 * 0.7 * w * np.eye(2))


def test_servo_instants_are_nodes_and_take_the_right_limit_of_a_repeated_time():
    t = np.concatenate([np.arange(0, 11) * 1e-4, [1e-3], np.arange(11, 21) * 1e-4])   # t = 1 ms twice
    s = servo_nodes(t, 2000.0)                     # every 5 steps of 0.1 ms
    assert np.flatnonzero(s).tolist() == [0, 5, 11, 16, 21]
    with pytest.raises(InputError) as exc:
        servo_nodes(t, 3000.0)
    assert exc.value.field == "rate_hz"


def test_an_encoder_leaves_the_joints_within_half_a_count_at_rest():
    case, robot, traj, ref = _ref()
    runs = {}
    for counts in (None, 2 ** 12, 2 ** 16):
        loop = ServoLoop(rate_hz=2000.0, rotor_inertia=(0.05, 0.05), counts_per_rev=counts)
        runs[counts] = track(robot, traj, make_controller("pd", bandwidth_hz=10.0), loop, payload=case.payload,
                             gravity=case.gravity, reference=ref, feedforward="elastic")
    hold = {c: np.max(np.abs(r.tracking_error[-2000:]), axis=0) for c, r in runs.items()}   # the last 0.1 s
    assert all(r.stable for r in runs.values())
    for counts in (2 ** 12, 2 ** 16):
        half = np.pi / counts
        assert np.all(hold[counts] <= half + hold[None])
        assert np.max(hold[counts]) > 10 * np.max(hold[None])      # the quantisation shows
    assert np.max(hold[2 ** 12]) > np.max(hold[2 ** 16])


def test_a_design_pose_sets_the_gains_of_the_run_and_of_the_analysis():
    from adeptsim.control import linear

    case, robot, traj, ref = _ref()
    other = ref.q_a[4000]                      # mid-path
    at_pick = make_controller("pd", bandwidth_hz=10.0)
    at_other = make_controller("pd", bandwidth_hz=10.0, pose=tuple(other))
    loop = ServoLoop(rate_hz=2000.0, rotor_inertia=(0.05, 0.05))
    a = linear.analyse(robot, ref.q_a[0], at_other, loop, payload=case.payload, gravity=case.gravity)
    b = linear.analyse(robot, ref.q_a[0], at_pick, loop, payload=case.payload, gravity=case.gravity)
    m_other = joint_inertia(robot, other[None], payload=case.payload)[0] + 0.05 * np.eye(2)
    assert np.allclose(np.diag(a.gains[0]), np.diag(m_other) * (2 * np.pi * 10.0) ** 2, rtol=1e-12)
    assert not np.allclose(a.gains[0], b.gains[0], rtol=1e-3)
    r = track(robot, traj, at_other, loop, payload=case.payload, gravity=case.gravity, reference=ref,
              feedforward="rigid")
    r0 = track(robot, traj, at_pick, loop, payload=case.payload, gravity=case.gravity, reference=ref,
               feedforward="rigid")
    assert r.stable and r0.stable and not np.allclose(r.tau, r0.tau)
    with pytest.raises(InputError) as exc:
        make_controller("pd", bandwidth_hz=10.0, pose=(0.1,))
    assert exc.value.field == "pose"
