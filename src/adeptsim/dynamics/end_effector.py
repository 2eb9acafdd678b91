"""Actual end-effector motion of the deformed mechanism: the elastic geometric and kinematic
models (sections 2.2.2 and 2.2.4; eqs. 2.96-2.97), in the compiled engine or in numpy as
:data:`adeptsim.dynamics.closed_loop.ENGINE` says."""

from __future__ import annotations

import numpy as np

from adeptsim.dynamics import closed_loop
from adeptsim.dynamics.closed_loop import CHUNK
from adeptsim.dynamics.closure import _arr, _jacobians, _singular_at, _solve_closure, convective_closure, solve_passive
from adeptsim.errors import ClosureError
from adeptsim.model.mechanism import DEFAULT_SINGULAR_TOL, N_A, N_P, Mechanism

__all__ = ["end_effector_motion"]


def end_effector_motion(
    mech: Mechanism, q_a, q_e, q_p_guess, qd_a, qd_e, qdd_a, qdd_e, *, chunk: int = CHUNK,
    singular_tol: float = DEFAULT_SINGULAR_TOL,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Actual end-effector motion of the deformed mechanism (elastic geometric and kinematic
    models, sections 2.2.2 and 2.2.4).

    Position: the loops closed with the deformed links, Newton from ``q_p_guess``
    (:func:`~adeptsim.model.mechanism.solve_passive`, replacing the garbled closed form of
    eqs. 2.66-2.79).  Velocity ``qd_p = J_a qd_a + J_e qd_e`` (eq. 2.96) and acceleration
    ``qdd_p = J_a qdd_a + J_e qdd_e + gamma`` (eq. 2.97, ``gamma`` of
    :func:`~adeptsim.dynamics.closure.convective_closure`), both at the deformed configuration.

    Returns ``X, V, A`` ``(n, 2)`` [m, m/s, m/s^2] and the passive coordinates ``q_p (n, 8)``.
    """
    qa = _arr(q_a, N_A, "q_a")
    n = qa.shape[0]
    out_p = np.empty((n, N_P))
    V = np.empty((n, 2))
    Acc = np.empty((n, 2))
    if closed_loop.ENGINE == "c":
        li, ld = closed_loop._link_table(mech)
        X = np.empty((n, 2))
        out_p[:] = q_p_guess
        qe = np.ascontiguousarray(q_e, dtype=float)
        par = np.array([mech.robot.base_offset, 1e-13, 30.0, singular_tol])
        bad = closed_loop._engine.elastic_motion(np.ascontiguousarray(qa), qe, out_p, np.ascontiguousarray(qd_a, dtype=float),
                                     np.ascontiguousarray(qd_e, dtype=float), np.ascontiguousarray(qdd_a, dtype=float),
                                     np.ascontiguousarray(qdd_e, dtype=float), li, ld, par, mech.n_e, X, V, Acc)
        if bad != -1:
            k, code = bad
            if code == 1:
                _singular_at(mech, qa, qe, out_p, k, singular_tol)
            exc = ClosureError(f"configuration {k}: loop closure did not converge in 30 Newton steps; "
                               "the elastic deformation is too large")
            exc.index = k
            raise exc
        return X, V, Acc, out_p
    for s in range(0, n, chunk):
        sl = slice(s, min(s + chunk, n))
        qp = solve_passive(mech, qa[sl], q_e[sl], q_p_guess[sl], singular_tol=singular_tol)
        wc, J = _jacobians(mech, qa[sl], q_e[sl], qp, singular_tol)
        qd_i = np.concatenate([qd_a[sl], qd_e[sl]], axis=1)
        qdd_i = np.concatenate([qdd_a[sl], qdd_e[sl]], axis=1)
        qd_p = np.einsum("npi,ni->np", J, qd_i)
        w = convective_closure(mech, qa[sl], q_e[sl], qp, qd_a[sl], qd_e[sl], qd_p)
        gamma = -_solve_closure(wc, w)
        out_p[sl] = qp
        V[sl] = qd_p[:, 6:8]
        Acc[sl] = np.einsum("npi,ni->np", J[:, 6:8, :], qdd_i) + gamma[:, 6:8]
    return out_p[:, 6:8].copy(), V, Acc, out_p
