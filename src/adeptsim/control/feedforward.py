"""Feedforward torques of the joint loop, as a series on the integration nodes.

* ``"none"``: zero;
* ``"rigid"``: the rigid inverse dynamics of the planned motion, ``tau = M*_aa qdd_a + H*_a``
  of the undeformed mechanism along the planned joint motion (eqs. 2.44-2.45 with ``q_e = 0``:
  the torques of a rigid robot of the same links and payload, gravity included);
* ``"elastic"``: the elastic inverse model's torques (eqs. 2.49-2.50), those of the
  perfect-controller run :func:`~adeptsim.dynamics.simulate.simulate_cycle`.
"""

from __future__ import annotations

import numpy as np

from adeptsim.dynamics.closed_loop import reduced_dynamics
from adeptsim.dynamics.time_grid import distinct_runs
from adeptsim.errors import InputError

__all__ = ["FEEDFORWARD", "feedforward_torques", "rigid_torques"]

FEEDFORWARD = ("none", "rigid", "elastic")


def rigid_torques(mech, q_a, qd_a, qdd_a, q_p, *, payload: float, gravity) -> np.ndarray:
    """``M*_aa qdd_a + H*_a`` ``(n, 2)`` [N m] of the undeformed mechanism along ``q_a, qd_a,
    qdd_a (n, 2)`` with its rigid passive coordinates ``q_p (n, 8)`` (eqs. 2.44-2.45)."""
    new, idx = distinct_runs(q_a, qd_a, qdd_a)
    red = reduced_dynamics(mech, q_a[new], None, q_p[new], qd_a[new], payload=payload, gravity=gravity,
                           closure_terms=False)
    tau = np.einsum("nij,nj->ni", red.M[:, :2, :2], qdd_a[new]) + red.H[:, :2]
    return tau[idx]


def feedforward_torques(kind, mech, reference, *, payload: float, gravity) -> np.ndarray:
    """The feedforward ``kind`` (:data:`FEEDFORWARD`, or an array ``(n, 2)`` [N m] on the nodes)
    for the perfect-controller run ``reference`` (:class:`~adeptsim.dynamics.simulate.SimulationResult`)."""
    n = reference.t.size
    if not isinstance(kind, str):
        tau = np.asarray(kind, dtype=float)
        if tau.shape != (n, 2) or not np.all(np.isfinite(tau)):
            raise InputError("feedforward", f"a feedforward series must be finite, of shape ({n}, 2), got {tau.shape}")
        return tau
    if kind == "none":
        return np.zeros((n, 2))
    if kind == "elastic":
        return np.array(reference.tau, dtype=float)
    if kind == "rigid":
        from adeptsim.dynamics.closure import rigid_passive

        qp = rigid_passive(mech.robot, reference.q_a)
        return rigid_torques(mech, reference.q_a, reference.qd_a, reference.qdd_a, qp, payload=payload,
                             gravity=gravity)
    raise InputError("feedforward", f"feedforward = {kind!r}; allowed: {', '.join(FEEDFORWARD)} or a torque series")
