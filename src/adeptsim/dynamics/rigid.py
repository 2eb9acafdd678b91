"""Rigid-body inverse dynamics of the five-bar, by virtual power (reference for the rigid limit).

An independent check of the elastic model: it shares no code with :mod:`adeptsim.model` or
:mod:`adeptsim.dynamics.idm`, only the rigid inverse geometric model
:func:`adeptsim.kinematics.igm` (for the four link angles).  The links are rigid uniform
rods (mass ``m = rho A l``, centre of mass at mid-length, central inertia ``m l^2 / 12``), the
payload a point mass at the end effector.

Kinematics (derived here, eqs. 2.80-2.85 in substance): with ``u(q) = (cos q, sin q)`` and
``n(q) = (-sin q, cos q)``, leg ``i`` gives ``V = l1 qd_i1 n_i1 + l2 qd_i2 n_i2`` and
``A = l1 (qdd_i1 n_i1 - qd_i1^2 u_i1) + l2 (qdd_i2 n_i2 - qd_i2^2 u_i2)``, a 2x2 solve per leg
for the rates and accelerations of its two links.

Virtual power: for a virtual actuator rate ``delta q_a = e_k`` the loop closure gives the
virtual end-effector velocity ``dX`` and distal rates ``dq_12``, ``dq_22`` from
``dX - l2 dq_i2 n_i2 = l1 dq_i1 n_i1`` (i = 1, 2; four equations), and::

    tau_k = sum_links [ m (a_c - g) . dr_c + I_c alpha dtheta ] + m_tool (A - g) . dX

with ``a_c``, ``dr_c`` the acceleration and virtual velocity of each centre of mass.
"""

from __future__ import annotations

import numpy as np

from adeptsim import kinematics
from adeptsim.errors import InputError
from adeptsim.robot import Robot

__all__ = ["rigid_inverse_dynamics"]


def _u(q):
    return np.stack([np.cos(q), np.sin(q)], axis=-1)


def _n(q):
    return np.stack([-np.sin(q), np.cos(q)], axis=-1)


def _solve2(c1, c2, rhs):
    """Solve ``[c1 c2] x = rhs`` for stacked 2-vectors (n, 2)."""
    det = c1[:, 0] * c2[:, 1] - c1[:, 1] * c2[:, 0]
    x1 = (rhs[:, 0] * c2[:, 1] - rhs[:, 1] * c2[:, 0]) / det
    x2 = (c1[:, 0] * rhs[:, 1] - c1[:, 1] * rhs[:, 0]) / det
    return x1, x2


def rigid_inverse_dynamics(robot: Robot, X, V, A, *, payload: float = 0.0, gravity=(0.0, 9.81)) -> np.ndarray:
    """Actuator torques ``(n, 2)`` [N m] of the rigid five-bar following ``X, V, A`` ``(n, 2)``.

    ``payload`` [kg] is a point mass at the end effector; ``gravity`` ``(2,)`` [m/s^2] the
    gravitational acceleration (+y away from the base by default, docs/thesis_account.md).
    """
    Xa = np.atleast_2d(np.asarray(X, dtype=float))
    Va = np.atleast_2d(np.asarray(V, dtype=float))
    Aa = np.atleast_2d(np.asarray(A, dtype=float))
    if not (Xa.shape == Va.shape == Aa.shape and Xa.shape[1:] == (2,)):
        raise InputError("trajectory", "X, V and A must all have shape (n, 2)")
    mp = float(payload)
    if not mp >= 0:
        raise InputError("payload", f"payload = {payload!r} kg; must be >= 0")
    g = np.asarray(gravity, dtype=float)
    l1, l2 = robot.proximal.length, robot.distal.length
    m1, m2 = robot.link_mass(robot.proximal), robot.link_mass(robot.distal)
    I1, I2 = m1 * l1**2 / 12.0, m2 * l2**2 / 12.0
    q = kinematics.igm(robot, Xa, unwrap=False)
    n = Xa.shape[0]
    legs = []
    for i in (0, 1):
        q1, q2 = q[:, 2 * i], q[:, 2 * i + 1]
        u1, u2, n1, n2 = _u(q1), _u(q2), _n(q1), _n(q2)
        w1, w2 = _solve2(l1 * n1, l2 * n2, Va)
        rhs = Aa + l1 * w1[:, None] ** 2 * u1 + l2 * w2[:, None] ** 2 * u2
        al1, al2 = _solve2(l1 * n1, l2 * n2, rhs)
        legs.append(dict(u1=u1, u2=u2, n1=n1, n2=n2, w1=w1, w2=w2, al1=al1, al2=al2))
    # virtual motions for delta q_a = e_k: unknowns (dX (2), dq12, dq22)
    Mv = np.zeros((n, 4, 4))
    for i, L in enumerate(legs):
        Mv[:, 2 * i:2 * i + 2, 0:2] = np.eye(2)
        Mv[:, 2 * i:2 * i + 2, 2 + i] = -l2 * L["n2"]
    tau = np.zeros((n, 2))
    for k in (0, 1):
        rhs = np.zeros((n, 4))
        rhs[:, 2 * k:2 * k + 2] = l1 * legs[k]["n1"]
        sol = np.linalg.solve(Mv, rhs[:, :, None])[:, :, 0]
        dX = sol[:, 0:2]
        total = mp * np.einsum("ni,ni->n", Aa - g, dX)
        for i, L in enumerate(legs):
            dq1 = np.full(n, 1.0 if i == k else 0.0)
            dq2 = sol[:, 2 + i]
            # proximal link
            ac = 0.5 * l1 * (L["al1"][:, None] * L["n1"] - L["w1"][:, None] ** 2 * L["u1"])
            drc = 0.5 * l1 * dq1[:, None] * L["n1"]
            total += m1 * np.einsum("ni,ni->n", ac - g, drc) + I1 * L["al1"] * dq1
            # distal link
            aE = l1 * (L["al1"][:, None] * L["n1"] - L["w1"][:, None] ** 2 * L["u1"])
            ac = aE + 0.5 * l2 * (L["al2"][:, None] * L["n2"] - L["w2"][:, None] ** 2 * L["u2"])
            drc = l1 * dq1[:, None] * L["n1"] + 0.5 * l2 * dq2[:, None] * L["n2"]
            total += m2 * np.einsum("ni,ni->n", ac - g, drc) + I2 * L["al2"] * dq2
        tau[:, k] = total
    return tau
