"""Gains of the joint controllers from the rigid joint loop.

The rigid joint dynamics at a configuration is ``M*_aa qdd_a = tau`` with ``M*_aa`` the actuated
block of the reduced mass matrix (eq. 2.44) of the undeformed mechanism at rest, the rigid
reduced mass (payload included).  Per motor ``i`` (the cross inertia ``M*_12`` left to the
loop), a PD of bandwidth ``omega = 2 pi f`` and damping ratio ``zeta`` places the poles of
``m_ii s^2 + k_d s + k_p`` at ``omega`` and ``zeta``::

    k_p = m_ii omega^2,  k_d = 2 zeta omega m_ii

and a PID those of ``m_ii s^3 + k_d s^2 + k_p s + k_i = m_ii (s + r omega)(s^2 + 2 zeta omega s
+ omega^2)`` (``r`` the integral ratio)::

    k_p = m_ii omega^2 (1 + 2 zeta r),  k_d = m_ii omega (2 zeta + r),  k_i = m_ii r omega^3

The computed-torque controller multiplies the same per-unit-mass gains (``m_ii = 1``) by the
full ``M*_aa`` of the current configuration, so every configuration gets the design poles.
``m_ii`` is taken at one pose (e.g. the pick pose) or scheduled along the reference path.
"""

from __future__ import annotations

import numpy as np

from adeptsim.checks import number
from adeptsim.dynamics.closed_loop import reduced_dynamics
from adeptsim.dynamics.closure import rigid_passive
from adeptsim.errors import InputError
from adeptsim.model import mechanism as mm

__all__ = ["joint_inertia", "pole_gains"]


def joint_inertia(robot, q_a, *, payload: float, q_p=None) -> np.ndarray:
    """Rigid reduced mass ``M*_aa`` ``(n, 2, 2)`` [kg m^2] at the actuated angles ``q_a (n, 2)``
    [rad] (eq. 2.44, undeformed mechanism; ``q_p`` its passive coordinates, default the rigid
    loop closure)."""
    qa = np.atleast_2d(np.asarray(q_a, dtype=float))
    if qa.ndim != 2 or qa.shape[1] != 2 or not np.all(np.isfinite(qa)):
        raise InputError("q_a", f"expected finite actuated angles (n, 2) [rad], got shape {qa.shape}")
    mech = mm.build_mechanism(robot)
    qp = rigid_passive(robot, qa) if q_p is None else np.asarray(q_p, dtype=float)
    red = reduced_dynamics(mech, qa, None, qp, np.zeros_like(qa), payload=payload, closure_terms=False)
    return red.M[:, :2, :2].copy()


def pole_gains(bandwidth_hz: float, damping_ratio: float, inertia, *, integral_ratio: float = 0.0) -> np.ndarray:
    """``(n, 3, 2, 2)`` diagonal gain matrices ``K_p, K_d, K_i`` of the module docstring for the
    per-motor inertias ``diag(inertia)`` (``inertia (n, 2, 2)``, or ``(n, 2)``); SI units."""
    f = number(bandwidth_hz, "bandwidth_hz", "Hz")
    z = number(damping_ratio, "damping_ratio")
    r = number(integral_ratio, "integral_ratio", strict=False)
    m = np.asarray(inertia, dtype=float)
    m = np.diagonal(m, axis1=-2, axis2=-1) if m.ndim == 3 else np.atleast_2d(m)
    w = 2.0 * np.pi * f
    out = np.zeros((m.shape[0], 3, 2, 2))
    for i in range(2):
        out[:, 0, i, i] = m[:, i] * w * w * (1.0 + 2.0 * z * r)
        out[:, 1, i, i] = m[:, i] * w * (2.0 * z + r)
        out[:, 2, i, i] = m[:, i] * r * w ** 3
    return out
