"""Joint rates and accelerations of both legs from the end-effector motion, eqs. (2.80)-(2.85)
(section 2.2.3 of the thesis), and the rigid joint-space trajectory of a task-space one;
conventions in :mod:`adeptsim.kinematics`."""

from __future__ import annotations

from typing import Any

import numpy as np

from adeptsim.errors import InputError
from adeptsim.kinematics._arrays import _as_joints, _as_points, _out
from adeptsim.kinematics.geometry import igm
from adeptsim.robot import Robot

__all__ = ["joint_rates", "joint_accels", "joint_motion", "joint_trajectory"]


def _leg_terms(robot: Robot, q: np.ndarray) -> tuple[tuple, tuple]:
    """``(l1, l2, cos q_i1, sin q_i1, cos q_i2, sin q_i2, sin(q_i2 - q_i1))`` of both legs, the
    trigonometry of ``q (n, 4)`` evaluated once for both legs."""
    l1, l2 = robot.proximal.length, robot.distal.length
    c, s = np.cos(q), np.sin(q)
    s21 = np.sin(q[:, [1, 3]] - q[:, [0, 2]])  # det B_Li = l1 l2 sin(q_i2 - q_i1)
    return tuple((l1, l2, c[:, 2 * i], s[:, 2 * i], c[:, 2 * i + 1], s[:, 2 * i + 1], s21[:, i]) for i in (0, 1))


def _solve_leg(l1, l2, c1, s1, c2, s2, s21, v):
    """Solve B_Li w = v (eq. 2.81) in closed form; B_Li^-1 = adj(B_Li) / (l1 l2 sin(q_i2 - q_i1))."""
    with np.errstate(divide="ignore", invalid="ignore"):
        w1 = (c2 * v[:, 0] + s2 * v[:, 1]) / (l1 * s21)
        w2 = -(c1 * v[:, 0] + s1 * v[:, 1]) / (l2 * s21)
    return w1, w2


def joint_rates(robot: Robot, q: Any, Xd: Any) -> np.ndarray:
    """Joint rates of both legs from the end-effector velocity, eqs. (2.80)-(2.83).

    Differentiating the loop closure of leg i (eq. 2.58/2.59) gives
    ``Xd = B_Li [qd_i1, qd_i2]`` with ``B_Li = [[-l1 sin q_i1, -l2 sin q_i2],
    [l1 cos q_i1, l2 cos q_i2]]`` (eq. 2.81) and ``det B_Li = l1 l2 sin(q_i2 - q_i1)``, so
    (closed-form inverse)::

        qd_i1 =  (cos q_i2 xd + sin q_i2 yd) / (l1 sin(q_i2 - q_i1))
        qd_i2 = -(cos q_i1 xd + sin q_i1 yd) / (l2 sin(q_i2 - q_i1))

    Parameters: ``q`` ``(n, 4)`` [rad] (from :func:`igm`), ``Xd`` ``(n, 2)`` [m/s].
    Returns ``qd`` ``(n, 4)`` [rad/s] (``(4,)`` for single-sample input).  Infinite at a
    serial (type I) singularity.
    """
    qa, single = _as_joints(q)
    Xda, single_x = _as_points(Xd, "Xd")
    if Xda.shape[0] != qa.shape[0]:
        raise InputError("Xd", f"{Xda.shape[0]} samples for {qa.shape[0]} joint samples")
    return _out(_rates(_leg_terms(robot, qa), Xda), single and single_x)


def _rates(terms, Xd: np.ndarray) -> np.ndarray:
    qd = np.empty((Xd.shape[0], 4))
    for leg in (0, 1):
        qd[:, 2 * leg], qd[:, 2 * leg + 1] = _solve_leg(*terms[leg], Xd)
    return qd


def _accels(terms, qd: np.ndarray, Xdd: np.ndarray) -> np.ndarray:
    qdd = np.empty((Xdd.shape[0], 4))
    for leg in (0, 1):
        l1, l2, c1, s1, c2, s2, s21 = terms[leg]
        w1, w2 = qd[:, 2 * leg], qd[:, 2 * leg + 1]
        rhs = np.empty_like(Xdd)
        rhs[:, 0] = Xdd[:, 0] + l1 * w1**2 * c1 + l2 * w2**2 * c2
        rhs[:, 1] = Xdd[:, 1] + l1 * w1**2 * s1 + l2 * w2**2 * s2
        qdd[:, 2 * leg], qdd[:, 2 * leg + 1] = _solve_leg(l1, l2, c1, s1, c2, s2, s21, rhs)
    return qdd


def joint_motion(robot: Robot, q: Any, Xd: Any, Xdd: Any) -> tuple[np.ndarray, np.ndarray]:
    """:func:`joint_rates` and :func:`joint_accels` in one call (eqs. 2.80-2.85), the leg
    trigonometry evaluated once.  ``q`` ``(n, 4)``, ``Xd``, ``Xdd`` ``(n, 2)``; returns
    ``(qd, qdd)``, each ``(n, 4)``."""
    qa, _ = _as_joints(q)
    Xda, _ = _as_points(Xd, "Xd")
    Xdda, _ = _as_points(Xdd, "Xdd")
    if not (qa.shape[0] == Xda.shape[0] == Xdda.shape[0]):
        raise InputError("Xdd", "q, Xd and Xdd must have the same number of samples")
    terms = _leg_terms(robot, qa)
    qd = _rates(terms, Xda)
    return qd, _accels(terms, qd, Xdda)


def joint_accels(robot: Robot, q: Any, qd: Any, Xdd: Any) -> np.ndarray:
    """Joint accelerations of both legs, eqs. (2.84)-(2.85).

    Differentiating eq. 2.81 once more: ``Xdd = B_Li qdd_Li + Bdot_Li qd_Li`` with
    ``Bdot_Li qd_Li = -l1 qd_i1^2 u(q_i1) - l2 qd_i2^2 u(q_i2)``, ``u(q) = (cos q, sin q)``, so

        ``qdd_Li = B_Li^-1 (Xdd + l1 qd_i1^2 u(q_i1) + l2 qd_i2^2 u(q_i2))``.

    (Eq. 2.85 prints ``qdot_L2`` in the leg-i formula; it is ``qdot_Li``.)

    Parameters: ``q`` ``(n, 4)`` [rad], ``qd`` ``(n, 4)`` [rad/s] (from :func:`joint_rates`),
    ``Xdd`` ``(n, 2)`` [m/s^2].  Returns ``qdd`` ``(n, 4)`` [rad/s^2].
    """
    qa, single = _as_joints(q)
    qda, _ = _as_joints(qd, "qd")
    Xdda, single_x = _as_points(Xdd, "Xdd")
    if not (qa.shape[0] == qda.shape[0] == Xdda.shape[0]):
        raise InputError("Xdd", "q, qd and Xdd must have the same number of samples")
    return _out(_accels(_leg_terms(robot, qa), qda, Xdda), single and single_x)


def joint_trajectory(robot: Robot, traj: Any) -> dict[str, np.ndarray]:
    """Rigid joint-space trajectory of a sampled task-space trajectory (section 3.3).

    ``traj`` is any object with ``position``, ``velocity`` and ``acceleration`` ``(n, 2)``
    arrays ([m], [m/s], [m/s^2]), e.g. the result of ``adeptsim.trajectory.sample_trajectory``.
    Returns ``dict(q, qd, qdd)``, each ``(n, 4)`` (eqs. 2.58-2.65, 2.80-2.85); ``q`` is
    unwrapped along time.  Raises :class:`ReachError` if a sample is out of reach.
    """
    q = igm(robot, np.asarray(traj.position, dtype=float), unwrap=True)
    qd, qdd = joint_motion(robot, q, traj.velocity, traj.acceleration)
    return {"q": q, "qd": qd, "qdd": qdd}
