"""Rigid geometric / kinematic model of the five-bar (thesis section 2.2.1, 2.2.3, 2.3.2)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from adeptsim.errors import InputError, ReachError
from adeptsim.kinematics import (
    check_reachable,
    dgm,
    igm,
    joint_accels,
    joint_rates,
    joint_trajectory,
    singularity_measures,
    workspace_map,
)
from adeptsim.robot import Robot

ROBOT = Robot()  # Table 2.2 geometry, working mode (+1, -1) (docs/thesis_account.md)
L1, L2, A = ROBOT.proximal.length, ROBOT.distal.length, ROBOT.base_offset
MODES = [(1, -1), (-1, 1), (1, 1), (-1, -1)]
SETTINGS = settings(max_examples=150, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.filter_too_much])

coord_x = st.floats(-0.6, 0.6, allow_nan=False)
coord_y = st.floats(-0.6, 0.65, allow_nan=False)


def loop_points(q: np.ndarray, robot: Robot = ROBOT) -> tuple[np.ndarray, np.ndarray]:
    """End-effector position seen from the left and the right leg (eqs. 2.58, 2.59)."""
    l1, l2, a = robot.proximal.length, robot.distal.length, robot.base_offset
    q = np.atleast_2d(q)
    left = np.column_stack([-a + l1 * np.cos(q[:, 0]) + l2 * np.cos(q[:, 1]),
                            l1 * np.sin(q[:, 0]) + l2 * np.sin(q[:, 1])])
    right = np.column_stack([a + l1 * np.cos(q[:, 2]) + l2 * np.cos(q[:, 3]),
                             l1 * np.sin(q[:, 2]) + l2 * np.sin(q[:, 3])])
    return left, right


def reachable(x: float, y: float, robot: Robot = ROBOT) -> bool:
    l1, l2, a = robot.proximal.length, robot.distal.length, robot.base_offset
    return all(abs(l1 - l2) < np.hypot(x - b, y) < l1 + l2 for b in (-a, a))


# ------------------------------------------------------------------ round trips
@pytest.mark.parametrize("mode", MODES)
@SETTINGS
@given(x=coord_x, y=coord_y)
def test_dgm_igm_round_trip(mode, x, y):
    robot = replace(ROBOT, working_mode=mode)
    assume(reachable(x, y, robot))
    q = igm(robot, [x, y])
    m = singularity_measures(robot, q)
    # 1e-12 m needs a configuration that is not nearly singular (the DGM circle intersection
    # loses digits like 1/sqrt of the distance to a type II singularity).
    assume(m["serial"].min() > 0.05 and m["parallel"] > 0.05)
    left, right = loop_points(q, robot)
    np.testing.assert_allclose(left[0], [x, y], rtol=0, atol=1e-12)
    np.testing.assert_allclose(right[0], [x, y], rtol=0, atol=1e-12)
    # working mode: sign(sin(q_i2 - q_i1)) = -eps_i (module docstring)
    assert np.sign(np.sin(q[1] - q[0])) == -mode[0]
    assert np.sign(np.sin(q[3] - q[2])) == -mode[1]
    assembly = int(np.sign(np.sin(q[3] - q[1])))
    np.testing.assert_allclose(dgm(robot, q[0], q[2], assembly=assembly), [x, y], rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode", [(1, -1), (-1, 1)])
def test_dgm_default_assembly_round_trip_vectorised(mode):
    """Default DGM (assembly chosen from the working mode) inverts the IGM over the workspace."""
    robot = replace(ROBOT, working_mode=mode)
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(-0.5, 0.5, 5000), rng.uniform(0.05, 0.6, 5000)])
    X = X[[reachable(*p, robot) for p in X]]
    from adeptsim.kinematics.geometry import _igm_unchecked

    q, _ = _igm_unchecked(robot, X)
    m = singularity_measures(robot, q)
    good = (m["serial"].min(axis=1) > 0.05) & (m["parallel"] > 0.05)
    if mode == (1, -1):
        good &= np.sin(q[:, 3] - q[:, 1]) > 0  # the thesis's assembly mode
    assert good.sum() > 1000
    Xb = dgm(robot, q[good, 0], q[good, 2])
    assert np.abs(Xb - X[good]).max() < 1e-12


def test_igm_thesis_point_and_shapes():
    q = igm(ROBOT, [0.0, 0.3])
    assert q.shape == (4,)
    # symmetric robot and point: q21 = pi - q11, q22 = pi - q12
    np.testing.assert_allclose([q[2], q[3]], [np.pi - q[0], np.pi - q[1]], atol=1e-14)
    assert np.pi / 2 < q[0] < np.pi  # left elbow out to the left (elbows-out mode)
    assert igm(ROBOT, np.array([[0.0, 0.3], [0.1, 0.3]])).shape == (2, 4)
    with pytest.raises(InputError):
        igm(ROBOT, np.zeros((3, 3)))
    with pytest.raises(InputError, match="sample 1 is not finite"):
        igm(ROBOT, [[0.0, 0.3], [np.nan, 0.3]])


def test_igm_unreachable_names_first_index():
    X = np.array([[0.0, 0.3], [0.0, 0.7], [0.0, 0.9]])
    with pytest.raises(ReachError, match=r"sample 1, X = \(0\.0000, 0\.7000\) m: outside the workspace"):
        igm(ROBOT, X)
    with pytest.raises(ReachError, match="<"):  # too close to the base: |X - b| < l2 - l1
        igm(ROBOT, [-0.1, 0.05])


def test_dgm_loop_cannot_close():
    # with Table 2.2 the elbows are at most 2 a + 2 l1 = 0.68 m < 2 l2 apart: widen the base
    wide = replace(ROBOT, base_offset=0.3)
    with pytest.raises(ReachError, match="loop cannot close"):
        dgm(wide, [np.pi / 2, np.pi], [np.pi / 2, 0.0])


# ------------------------------------------------------------------ rates and accelerations
def circle(t):
    """Circle of radius 0.05 m about (0.05, 0.35), 2 rev/s, with exact derivatives."""
    w, r, c = 4 * np.pi, 0.05, np.array([0.05, 0.35])
    cs, sn = np.cos(w * t), np.sin(w * t)
    X = c + r * np.column_stack([cs, sn])
    Xd = r * w * np.column_stack([-sn, cs])
    Xdd = -r * w**2 * np.column_stack([cs, sn])
    return X, Xd, Xdd


def polynomial_curve(t):
    """A cubic-in-time planar curve across the thesis placement."""
    X = np.column_stack([-0.2 + 0.5 * t - 0.1 * t**3, 0.3 + 0.1 * t**2 - 0.08 * t**3])
    Xd = np.column_stack([0.5 - 0.3 * t**2, 0.2 * t - 0.24 * t**2])
    Xdd = np.column_stack([-0.6 * t, 0.2 - 0.48 * t])
    return X, Xd, Xdd


@pytest.mark.parametrize("curve", [circle, polynomial_curve])
@pytest.mark.parametrize("mode", [(1, -1), (-1, 1)])
def test_joint_rates_and_accels_match_finite_differences(curve, mode):
    robot = replace(ROBOT, working_mode=mode)
    t = np.linspace(0.0, 1.0, 201)
    h = 1e-4
    X, Xd, Xdd = curve(t)
    q = igm(robot, X)
    qd = joint_rates(robot, q, Xd)
    qdd = joint_accels(robot, q, qd, Xdd)
    qp = igm(robot, curve(t + h)[0], unwrap=False)
    qm = igm(robot, curve(t - h)[0], unwrap=False)
    q0 = igm(robot, X, unwrap=False)

    def wrap(d):
        return np.angle(np.exp(1j * d))

    fd1 = wrap(qp - qm) / (2 * h)
    fd2 = (wrap(qp - q0) - wrap(q0 - qm)) / h**2
    scale1 = np.abs(qd).max()
    scale2 = np.abs(qdd).max()
    assert np.abs(fd1 - qd).max() < 1e-6 * scale1
    assert np.abs(fd2 - qdd).max() < 1e-5 * scale2
    # rates reproduce the task velocity through each leg (eq. 2.81)
    for i, b in ((0, -A), (1, A)):
        q1, q2, w1, w2 = q[:, 2 * i], q[:, 2 * i + 1], qd[:, 2 * i], qd[:, 2 * i + 1]
        vx = -L1 * np.sin(q1) * w1 - L2 * np.sin(q2) * w2
        vy = L1 * np.cos(q1) * w1 + L2 * np.cos(q2) * w2
        np.testing.assert_allclose(np.column_stack([vx, vy]), Xd, atol=1e-13)


def test_single_sample_rates():
    X, Xd, Xdd = circle(np.array([0.1]))
    q = igm(ROBOT, X[0])
    qd = joint_rates(ROBOT, q, Xd[0])
    assert qd.shape == (4,)
    assert joint_accels(ROBOT, q, qd, Xdd[0]).shape == (4,)
    np.testing.assert_allclose(qd, joint_rates(ROBOT, q[None], Xd)[0])


def test_joint_trajectory_uses_position_velocity_acceleration():
    class Traj:
        pass

    tr = Traj()
    tr.t = np.linspace(0, 1, 50)
    tr.position, tr.velocity, tr.acceleration = polynomial_curve(tr.t)
    out = joint_trajectory(ROBOT, tr)
    assert set(out) == {"q", "qd", "qdd"}
    assert all(v.shape == (50, 4) for v in out.values())
    np.testing.assert_allclose(out["qd"], joint_rates(ROBOT, out["q"], tr.velocity))


# ------------------------------------------------------------------ continuity
def test_angles_continuous_across_branch_cut():
    """The thesis traverse (y = 0.30) passes above the left base: q11 crosses pi there."""
    x = np.linspace(-0.175, 0.175, 3501)
    X = np.column_stack([x, np.full_like(x, 0.30)])
    raw = igm(ROBOT, X, unwrap=False)
    assert np.abs(np.diff(raw, axis=0)).max() > np.pi  # the principal values do jump
    q = igm(ROBOT, X)
    assert np.abs(np.diff(q, axis=0)).max() < 0.01
    np.testing.assert_allclose(np.angle(np.exp(1j * (q - raw))), 0.0, atol=1e-12)
    assert np.all(np.abs(q[0]) <= np.pi)


# ------------------------------------------------------------------ singularities
def test_singularity_measures_values():
    q = igm(ROBOT, [0.0, 0.3])
    m = singularity_measures(ROBOT, q)
    assert m["serial"].shape == (2,)
    np.testing.assert_allclose(m["serial"], abs(np.sin(q[1] - q[0])))
    np.testing.assert_allclose(m["parallel"], abs(np.sin(q[1] - q[3])))
    assert 0 < m["transmission"] <= 1
    # transmission = 1 / cond(J) of the numerically built Jacobian dX/dq_a
    h = 1e-7
    J = np.column_stack([
        (dgm(ROBOT, q[0] + h, q[2]) - dgm(ROBOT, q[0] - h, q[2])) / (2 * h),
        (dgm(ROBOT, q[0], q[2] + h) - dgm(ROBOT, q[0], q[2] - h)) / (2 * h),
    ])
    np.testing.assert_allclose(m["transmission"], 1 / np.linalg.cond(J), rtol=1e-6)
    # a stretched left leg is a type I singularity: all figures vanish together
    l1, l2 = L1, L2
    Xs = np.array([-A + (l1 + l2) * np.cos(1.3), (l1 + l2) * np.sin(1.3)])
    ms = singularity_measures(ROBOT, igm(ROBOT, Xs))
    assert ms["serial"][0] < 1e-6 and ms["transmission"] < 1e-6


def test_workspace_map_shapes_and_nan():
    xs = np.linspace(-0.6, 0.6, 61)
    ys = np.linspace(-0.1, 0.7, 41)
    wm = workspace_map(ROBOT, xs, ys)
    assert wm["reachable"].shape == (41, 61)
    for key in ("serial", "parallel", "transmission"):
        assert wm[key].shape == (41, 61)
        assert np.all(np.isnan(wm[key][~wm["reachable"]]))
        v = wm[key][wm["reachable"]]
        assert np.all((v >= 0) & (v <= 1))
    assert wm["reachable"][np.argmin(abs(ys - 0.3)), np.argmin(abs(xs))]
    assert not wm["reachable"][-1, 0]


# ------------------------------------------------------------------ check_reachable
def thesis_placement(n_per_mm: int = 4):
    """Default placement (docs/thesis_account.md): traverse y = 0.30 m, x in [-0.175, 0.175], pick/place at y = 0.325."""
    up = np.linspace(0.325, 0.30, 25 * n_per_mm + 1)
    tr = np.linspace(-0.175, 0.175, 350 * n_per_mm + 1)
    X = np.vstack([
        np.column_stack([np.full_like(up, -0.175), up]),
        np.column_stack([tr, np.full_like(tr, 0.30)])[1:],
        np.column_stack([np.full_like(up, 0.175), up[::-1]])[1:],
    ])
    return np.linspace(0, 1, len(X)), X


def transmission_by_hand(X=(0.0, 0.30), robot: Robot = ROBOT) -> float:
    """1 / cond(J) at X from the velocity loop of each leg, independent of adeptsim.kinematics:
    elbow by the law of cosines (working mode: elbows outwards), then differentiating
    X = E_i + l2 u_i gives u_i . Xd = l1 (u_i . n_i) qd_i1, so J = [u_1; u_2]^-1 diag(l1 u_i . n_i)."""
    l1, l2, a = robot.proximal.length, robot.distal.length, robot.base_offset
    X = np.asarray(X, dtype=float)
    rows, diag = [], []
    for b, side in ((-a, 1.0), (a, -1.0)):
        d = X - (b, 0.0)
        r = np.hypot(*d)
        q = np.arctan2(d[1], d[0]) + side * np.arccos((l1**2 + r**2 - l2**2) / (2 * l1 * r))
        u = (X - (b + l1 * np.cos(q), l1 * np.sin(q))) / l2
        rows.append(u)
        diag.append(l1 * (u @ (-np.sin(q), np.cos(q))))
    return float(1.0 / np.linalg.cond(np.linalg.solve(np.array(rows), np.diag(diag))))


def test_thesis_placement_is_reachable_and_well_conditioned():
    t, X = thesis_placement()
    m = check_reachable(ROBOT, t, X)
    # min conditioning figure along the placement: at (0, 0.30), where the hand calculation
    # above gives 0.64089 (the literal 0.6409 is that value rounded)
    assert transmission_by_hand((0.0, 0.30)) == pytest.approx(0.6409, abs=5e-5)
    assert m["transmission"].min() == pytest.approx(0.6409, abs=5e-4)
    assert m["serial"].min() > 0.78 and m["parallel"].min() > 0.9
    assert np.abs(np.diff(m["q"], axis=0)).max() < 0.01


def test_check_reachable_outside_workspace():
    t = np.linspace(0, 1, 101)
    X = np.column_stack([np.zeros_like(t), 0.3 + 0.5 * t])  # leaves at y ~ 0.613
    with pytest.raises(ReachError) as ei:
        check_reachable(ROBOT, t, X)
    msg = str(ei.value)
    assert "outside the workspace" in msg
    k = int(np.argmax(np.hypot(X[:, 0] - A, X[:, 1]) > L1 + L2))
    assert msg.startswith(f"t = {t[k]:.4f} s, X = ({X[k, 0]:.4f}, {X[k, 1]:.4f}) m:")


def test_check_reachable_near_serial_singularity():
    t = np.linspace(0, 1, 201)
    # radially outwards from the left base, towards full extension (|sin(q12 - q11)| -> 0)
    r = np.linspace(0.4, 0.62078, 201)  # l1 + l2 = 0.62079 m
    X = np.column_stack([-A + r * np.cos(1.4), r * np.sin(1.4)])
    m = singularity_measures(ROBOT, igm(ROBOT, X))
    k = int(np.argmax(m["serial"].min(axis=1) < 0.05))
    with pytest.raises(ReachError) as ei:
        check_reachable(ROBOT, t, X, margin=0.05)
    msg = str(ei.value)
    assert msg.startswith(f"t = {t[k]:.4f} s, X = ({X[k, 0]:.4f}, {X[k, 1]:.4f}) m: near serial singularity (type I)")
    assert "< margin 0.05)" in msg and "value 0.0" in msg


def test_check_reachable_near_parallel_singularity():
    # In the default (+1, -1) mode the Table 2.2 links admit no type II singularity (section
    # 2.3.2: "the relative sizing of the links do not allow a type II ... in the workspace").
    # In the elbows-in mode (-1, +1) the elbows meet at (0, sqrt(l1^2 - a^2)) and the distal
    # links are both vertical (q12 = q22) for X = (0, 0.218 + l2) ~ (0, 0.598).
    robot = replace(ROBOT, working_mode=(-1, 1))
    t = np.linspace(0, 1, 201)
    y = np.linspace(0.45, 0.60, 201)
    X = np.column_stack([np.zeros_like(y), y])
    m = singularity_measures(robot, igm(robot, X))
    assert m["parallel"].min() < 0.02 and m["serial"].min() > 0.3
    k = int(np.argmax(m["parallel"] < 0.05))
    with pytest.raises(ReachError) as ei:
        check_reachable(robot, t, X, margin=0.05)
    msg = str(ei.value)
    assert msg.startswith(f"t = {t[k]:.4f} s, X = ({X[k, 0]:.4f}, {X[k, 1]:.4f}) m: near parallel singularity (type II)")
    assert "< margin 0.05)" in msg
    # a separate parallel margin is honoured
    k2 = int(np.argmax(m["parallel"] < 0.3))
    with pytest.raises(ReachError, match=f"t = {t[k2]:.4f} s.*type II.*< margin 0.3\\)"):
        check_reachable(robot, t, X, margin=0.05, parallel_margin=0.3)


def test_default_mode_has_no_parallel_singularity():
    """Section 2.3.2: in the working mode of the thesis no type II singularity is reachable
    on the working side of the base (y > 0); mirrored below it, the mode is elbows-in and has one."""
    wm = workspace_map(ROBOT, np.linspace(-0.7, 0.7, 141), np.linspace(0.0, 0.7, 71))
    assert np.nanmin(wm["parallel"]) > 0.4
    below = workspace_map(ROBOT, np.linspace(-0.2, 0.2, 41), np.linspace(-0.6, -0.1, 51))
    assert np.nanmin(below["parallel"]) < 0.05


def test_check_reachable_bad_input():
    with pytest.raises(InputError):
        check_reachable(ROBOT, np.zeros(3), np.zeros((4, 2)))
