"""Loop closure of the elastic five-bar in the closed-loop model (eqs. 2.86-2.97): the passive
coordinates that close the loops (elastic IGM, section 2.2.2), the closure Jacobians
``J = [J_a, J_e] = -A^-1 [C B]`` (eq. 2.92), the convective passive accelerations
``gamma = -A^-1 (d^2 Psi/dq^2)[qd, qd]`` (eq. 2.97) and the passive coordinates of the
undeformed mechanism.

The closure matrix ``A`` is solved in closed form from its fixed structure (section comment
below), batched over configurations (axis 0); :mod:`adeptsim.model.mechanism` holds the
reference implementation with the full matrices ``A``, ``B``, ``C``, against which this one is
tested.  Used by the reduced dynamics (:mod:`adeptsim.dynamics.closed_loop`) and the
end-effector motion (:mod:`adeptsim.dynamics.end_effector`).
"""

from __future__ import annotations

import numpy as np

from adeptsim.checks import rows
from adeptsim.errors import ClosureError, ReachError
from adeptsim.model import mechanism as mm
from adeptsim.model.mechanism import DEFAULT_SINGULAR_TOL, N_A, N_P, Mechanism

__all__ = ["convective_closure", "solve_passive", "rigid_passive"]

_S = np.array([[0.0, -1.0], [1.0, 0.0]])  # R(theta)^T dR/dtheta


def _arr(x, width, name, n=None):
    """``x`` as ``(n, width)`` rows (:func:`adeptsim.checks.rows`)."""
    return rows(x, name, width, n)


def _convective(mech: Mechanism, q_a, q_e, q_p, qd_a, qd_e, qd_p) -> np.ndarray:
    """:func:`convective_closure` for configurations ``(n, .)`` and velocity sets ``(n, nv, .)``."""
    r = mech.robot
    n, nv = qd_a.shape[:2]
    out = np.empty((n, nv, 8))
    for leg, (prox, dist) in enumerate((("11", "12"), ("21", "22"))):
        for row, name, link, length, th, thd in (
            (4 * leg, prox, mech.proximal, r.proximal.length, q_a[:, leg], qd_a[:, :, leg]),
            (4 * leg + 2, dist, mech.distal, r.distal.length, q_p[:, 2 + 3 * leg], qd_p[:, :, 2 + 3 * leg]),
        ):
            es = mech.e_slices[name]
            v = q_e[:, es] @ link.tip.T                   # (n, 2)
            v[:, 0] += length
            vd = qd_e[:, :, es] @ link.tip.T              # (n, nv, 2)
            loc = thd[..., None] ** 2 * v[:, None, :] - 2.0 * thd[..., None] * (vd @ _S.T)
            c, sn = np.cos(th)[:, None], np.sin(th)[:, None]
            out[:, :, row] = c * loc[..., 0] - sn * loc[..., 1]
            out[:, :, row + 1] = sn * loc[..., 0] + c * loc[..., 1]
    return out


def convective_closure(mech: Mechanism, q_a, q_e, q_p, qd_a, qd_e, qd_p) -> np.ndarray:
    """``(d^2 Psi/dq^2)[qd, qd]`` of the loop equations (eqs. 2.86-2.89), ``(n, 8)`` [m/s^2].

    For a row block ``X_end - X_start - R(theta) v`` with ``v = (l, 0) + Phi(1) q_e``
    (``R' = R S``, ``S^2 = -I``) the second time derivative is
    ``Xdd_end - Xdd_start - R (thetadd S v + vdd) - R (-thetad^2 v + 2 thetad S vd)``; the
    velocity-quadratic part returned here is ``R (thetad^2 v - 2 thetad S vd)`` (eq. 2.97's
    ``Adot qd_p + Bdot qd_e + Cdot qd_a``, which the print garbles into squared rates).
    ``qdd_p = J_a qdd_a + J_e qdd_e - A^-1 (this)``.
    """
    return _convective(mech, q_a, q_e, q_p, qd_a[:, None, :], qd_e[:, None, :], qd_p[:, None, :])[:, 0, :]


# ----------------------------------------------------------------------------- loop closure
# The closure matrix A = dPsi/dq_p of eq. 2.93 has a fixed structure: for leg L (rows r0 = 4L,
# r1 = 4L + 2, passive columns p = 3L) A[r0:r0+2, p:p+2] = I, A[r1:r1+2, p:p+2] = -I,
# A[r1:r1+2, 6:8] = I and A[r1:r1+2, p+2] = -w_L with w_L = R(q_L2) S v_L2 (the distal link
# vector turned by 90 degrees).  A z = r is therefore solved in closed form (below) instead of
# by an 8 x 8 LU per configuration: the elbows follow from the Psi_1/Psi_3 rows, and the
# Psi_2/Psi_4 rows leave the 2 x 2 system [w_1, -w_2] (alpha, beta) = b_2 - b_1.
def _legs(mech: Mechanism, q_a, q_e, q_p):
    """Per leg: (cos, sin) of the proximal and distal frame angles and the tip vectors
    ``v = (l, 0) + Phi(1) q_e`` of both links in their floating frames ``(n, 2)``."""
    r = mech.robot
    out = []
    for leg, (prox, dist) in enumerate((("11", "12"), ("21", "22"))):
        v1 = q_e[:, mech.e_slices[prox]] @ mech.proximal.tip.T
        v2 = q_e[:, mech.e_slices[dist]] @ mech.distal.tip.T
        v1[:, 0] += r.proximal.length
        v2[:, 0] += r.distal.length
        t1, t2 = q_a[:, leg], q_p[:, 2 + 3 * leg]
        out.append((np.cos(t1), np.sin(t1), v1, np.cos(t2), np.sin(t2), v2))
    return out


def _rot(c, s, v):
    """``R(theta) v`` for ``v`` ``(n, 2)`` or ``(n, 2, k)`` (``c``, ``s`` of shape ``(n,)``)."""
    if v.ndim == 3:
        c, s = c[:, None], s[:, None]
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)


def _rot_S(c, s, v):
    """``R(theta) S v`` (``S`` the 90-degree turn), ``v`` ``(n, 2)``."""
    return np.stack([-c * v[:, 1] - s * v[:, 0], -s * v[:, 1] + c * v[:, 0]], axis=1)


def _closure_residual(mech, q_a, q_e, q_p, legs=None) -> np.ndarray:
    """``Psi`` of eqs. (2.86)-(2.89) ``(n, 8)`` [m], rows in the order of eq. 2.93."""
    legs = _legs(mech, q_a, q_e, q_p) if legs is None else legs
    r = mech.robot
    res = np.empty((q_a.shape[0], 8))
    for leg, (c1, s1, v1, c2, s2, v2) in enumerate(legs):
        Xe = q_p[:, 3 * leg:3 * leg + 2]
        res[:, 4 * leg:4 * leg + 2] = Xe - _rot(c1, s1, v1)
        res[:, 4 * leg] -= -r.base_offset if leg == 0 else r.base_offset
        res[:, 4 * leg + 2:4 * leg + 4] = q_p[:, 6:8] - Xe - _rot(c2, s2, v2)
    return res


def _closure_w(legs):
    """The columns ``w_L = R(q_L2) S v_L2`` ``(n, 2)`` of the closure matrix (section comment)."""
    return [_rot_S(c2, s2, v2) for (_, _, _, c2, s2, v2) in legs]


def _check_singular(w, q_p, tol):
    """Type II singularity test of :func:`adeptsim.model.mechanism.check_singular` on ``w``."""
    w1, w2 = w
    cross = w1[:, 0] * w2[:, 1] - w1[:, 1] * w2[:, 0]
    s = np.abs(cross) / (np.hypot(w1[:, 0], w1[:, 1]) * np.hypot(w2[:, 0], w2[:, 1]))
    bad = ~(s >= tol)
    if bad.any():
        k = int(np.argmax(bad))
        err = ReachError(
            f"configuration {k}, X = ({q_p[k, 6]:.4f}, {q_p[k, 7]:.4f}) m: parallel (type II) "
            f"singularity, the distal links are aligned (|sin(q12 - q22)| = {s[k]:.3g} < {tol:.3g}); "
            "the loop-closure matrix A of eq. 2.93 is singular")
        err.index = k
        raise err


def _solve_closure(w, r):
    """``A^-1 r`` for the closure matrix ``A`` of the columns ``w`` (section comment);
    ``r`` ``(n, 8)`` or ``(n, 8, k)``."""
    w1, w2 = w
    if r.ndim == 3:
        w1, w2 = w1[:, :, None], w2[:, :, None]
    z = np.empty_like(r)
    z[:, 0:2] = r[:, 0:2]
    z[:, 3:5] = r[:, 4:6]
    b1 = r[:, 2:4] + r[:, 0:2]
    d = r[:, 6:8] + r[:, 4:6] - b1
    den = w2[:, 0] * w1[:, 1] - w1[:, 0] * w2[:, 1]          # cross(w1, -w2)
    alpha = (w2[:, 0] * d[:, 1] - w2[:, 1] * d[:, 0]) / den   # cross(d, -w2) / den
    z[:, 2] = alpha
    z[:, 5] = (w1[:, 0] * d[:, 1] - w1[:, 1] * d[:, 0]) / den  # cross(w1, d) / den
    z[:, 6:8] = b1 + w1 * alpha[:, None]
    return z


def _jacobians(mech, q_a, q_e, q_p, singular_tol, legs=None):
    """``w`` (closure columns) and ``J = [J_a, J_e] = -A^-1 [C B]`` ``(n, 8, n_i)`` (eq. 2.92)."""
    legs = _legs(mech, q_a, q_e, q_p) if legs is None else legs
    w = _closure_w(legs)
    _check_singular(w, q_p, singular_tol)
    n, ne = q_a.shape[0], mech.n_e
    CB = np.zeros((n, 8, N_A + ne))
    for leg, ((c1, s1, v1, c2, s2, _), prox, dist) in enumerate(zip(legs, ("11", "21"), ("12", "22"))):
        r0, r1 = 4 * leg, 4 * leg + 2
        CB[:, r0:r0 + 2, leg] = -_rot_S(c1, s1, v1)
        ep, ed = mech.e_slices[prox], mech.e_slices[dist]
        CB[:, r0:r0 + 2, N_A + ep.start:N_A + ep.stop] = -_rot(c1, s1, np.broadcast_to(mech.proximal.tip, (n,) + mech.proximal.tip.shape))
        CB[:, r1:r1 + 2, N_A + ed.start:N_A + ed.stop] = -_rot(c2, s2, np.broadcast_to(mech.distal.tip, (n,) + mech.distal.tip.shape))
    return w, -_solve_closure(w, CB)


def solve_passive(mech: Mechanism, q_a, q_e, q_p0, *, tol: float = 1e-13, max_iter: int = 30,
                  singular_tol: float = DEFAULT_SINGULAR_TOL) -> np.ndarray:
    """Passive coordinates that close the loops for ``q_a``, ``q_e`` (elastic IGM, section
    2.2.2): Newton on ``Psi = 0`` from ``q_p0`` with the structured closure solve, to a residual
    of ``tol`` [m]; the same iteration as :func:`adeptsim.model.mechanism.solve_passive`.
    Raises :class:`~adeptsim.errors.ClosureError` (with ``index``, the first configuration that
    does not close) if it does not converge."""
    qp = np.array(q_p0, dtype=float)
    for _ in range(max_iter):
        legs = _legs(mech, q_a, q_e, qp)
        res = _closure_residual(mech, q_a, q_e, qp, legs)
        err = np.max(np.abs(res), axis=1)
        if np.all(err <= tol):
            return qp
        w = _closure_w(legs)
        _check_singular(w, qp, singular_tol)
        qp -= _solve_closure(w, res)
    k = int(np.argmax(~(err <= tol)))
    exc = ClosureError(f"configuration {k}: loop closure did not converge in {max_iter} Newton steps "
                       f"(residual {err[k]:.3g} m); the elastic deformation is too large")
    exc.index = k
    raise exc


def _singular_at(mech, q_a, q_e, q_p, k, singular_tol):
    """Raise the type II singularity error of configuration ``k`` (the compiled engine's report)."""
    sl = slice(k, k + 1)
    try:
        _check_singular(_closure_w(_legs(mech, q_a[sl], q_e[sl], q_p[sl])), q_p[sl], singular_tol)
    except ReachError as exc:
        exc.index = k
        raise ReachError(str(exc).replace("configuration 0", f"configuration {k}")) from None


def rigid_passive(robot, q_a, q_p_guess=None) -> np.ndarray:
    """Passive coordinates of the undeformed mechanism for actuated angles ``q_a`` ``(n, 2)``.

    The rigid direct geometric model (:func:`adeptsim.kinematics.dgm`, assembly mode of the
    working mode; or, when ``q_p_guess`` is given, the loop closure solved by Newton from it,
    which keeps the assembly mode of the guess).
    """
    from adeptsim import kinematics

    qa = _arr(q_a, N_A, "q_a")
    mech = mm.build_mechanism(robot)
    if q_p_guess is not None:
        return mm.solve_passive(mech, qa, None, _arr(q_p_guess, N_P, "q_p", qa.shape[0]))
    X = kinematics.dgm(robot, qa[:, 0], qa[:, 1])
    X = np.atleast_2d(X)
    a, l1 = robot.base_offset, robot.proximal.length
    E1 = np.column_stack([-a + l1 * np.cos(qa[:, 0]), l1 * np.sin(qa[:, 0])])
    E2 = np.column_stack([a + l1 * np.cos(qa[:, 1]), l1 * np.sin(qa[:, 1])])
    q12 = np.arctan2(X[:, 1] - E1[:, 1], X[:, 0] - E1[:, 0])
    q22 = np.arctan2(X[:, 1] - E2[:, 1], X[:, 0] - E2[:, 0])
    return np.column_stack([E1, q12, E2, q22, X])
