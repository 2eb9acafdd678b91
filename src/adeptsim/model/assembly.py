"""Mass, stiffness and gravity terms of the elastic five-bar assembled from its links
(sections 2.1.6 and 2.3.1 of the thesis): the global inertia matrix and its gradient (eqs.
2.20-2.28, 2.99), the stiffness ``K`` (eqs. 2.15-2.22), the generalized gravity forces (eqs.
2.30-2.33) and the modal mass matrix ``M_freq`` (eq. 2.104), in the coordinates
``q = (q_a, q_e, q_p)`` of :mod:`adeptsim.model.mechanism`.

Assembly (eqs. 2.20-2.25)
-------------------------
Each link's local mass matrix (:meth:`LinkModel.mass_matrix`, base velocity in the floating
frame) is rotated into the global frame, ``M_R,j = R_j M_j R_j^T`` with
``R_j = blockdiag(R(theta_j), 1, I_k)`` (eq. 2.25 prints ``blockdiag(R, I_k)``; the ``1`` for
``theta_j`` is implied), and scattered into the rows/columns of its coordinates; the rows and
columns of the fixed proximal bases are dropped (section 2.1.6, last bullet).  A tool mass
``m_tool`` adds ``m_tool I_2`` on ``(x, y)``.  ``K`` is block diagonal over the elastic
coordinates (eqs. 2.21, 2.22).
"""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError
from adeptsim.model.links import rotation
from adeptsim.model.mechanism import (_DR, DEFAULT_SINGULAR_TOL, LINK_NAMES, Mechanism, _coords, _tool,
                                      dependent_jacobians)

__all__ = ["inertia_matrix", "inertia_gradient", "stiffness_matrix", "gravity_forces", "frequency_mass_matrix"]


def _frame_angle(name: str, qa: np.ndarray, qp: np.ndarray) -> np.ndarray:
    return {"11": qa[:, 0], "12": qp[:, 2], "21": qa[:, 1], "22": qp[:, 5]}[name]


# ----------------------------------------------------------------------------- inertia
def _rotate(Ml: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``R_j M R_j^T`` with ``R_j = blockdiag(R, I)`` (eq. 2.25), batched."""
    out = Ml.copy()
    out[:, 0:2, :] = np.einsum("nij,njk->nik", R, Ml[:, 0:2, :])
    out[:, :, 0:2] = np.einsum("nij,nkj->nik", out[:, :, 0:2], R)
    return out


def _scatter(M: np.ndarray, Mj: np.ndarray, idx: np.ndarray) -> None:
    keep = idx >= 0
    g = idx[keep]
    M[:, g[:, None], g[None, :]] += Mj[:, keep][:, :, keep]


def inertia_matrix(mech: Mechanism, q_a, q_e, q_p, payload: float = 0.0) -> np.ndarray:
    """Global inertia matrix ``M(q)`` in the order ``(q_a, q_e, q_p)``, eqs. (2.20)-(2.25), (2.99).

    Returns ``(n, N, N)`` [kg, kg m, kg m^2].  ``q_e=None`` means the undeformed robot.
    ``payload`` [kg] is a point mass on the end-effector coordinates ``(x, y)``.
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    payload = _tool(payload)
    n = qa.shape[0]
    M = np.zeros((n, mech.n_q, mech.n_q))
    for name in LINK_NAMES:
        link = mech.link(name)
        Mj = link.mass_matrix(qe[:, mech.e_slices[name]])
        Mj = _rotate(Mj, rotation(_frame_angle(name, qa, qp)))
        _scatter(M, Mj, mech.link_index[name])
    p = mech.p_slice.start
    M[:, p + 6, p + 6] += payload
    M[:, p + 7, p + 7] += payload
    return M


def inertia_gradient(mech: Mechanism, q_a, q_e, q_p) -> np.ndarray:
    """``dM/dq_k`` for every coordinate, shape ``(n, N, N, N)`` (index k first), for eqs. 2.26-2.28.

    Only the frame angles ``theta_j`` (through ``R_j``, eq. 2.28) and the elastic coordinates
    (through ``M_j(q_e)``) enter ``M``; the tool mass is constant and does not appear.
    Intended for one or a few configurations at a time (memory ``n N^3``).
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    n, N = qa.shape[0], mech.n_q
    dM = np.zeros((n, N, N, N))
    for name in LINK_NAMES:
        link, idx = mech.link(name), mech.link_index[name]
        keep = idx >= 0
        g = idx[keep]
        Mj = link.mass_matrix(qe[:, mech.e_slices[name]])
        R = rotation(_frame_angle(name, qa, qp))
        # d/dtheta of R_j M R_j^T = R'_j M R_j^T + R_j M R'_j^T, R' = R _DR
        Rd = R @ _DR
        T = np.einsum("nij,njk->nik", Rd, Mj[:, 0:2, :])
        A = np.zeros_like(Mj)
        A[:, 0:2, :] = T
        A_rot = A.copy()
        A_rot[:, :, 0:2] = np.einsum("nij,nkj->nik", A[:, :, 0:2], R)
        dtheta = A_rot + np.swapaxes(A_rot, 1, 2)
        kt = idx[2]
        sub = dtheta[:, keep][:, :, keep]
        dM[:, kt, g[:, None], g[None, :]] += sub
        dMe = link.mass_matrix_gradient(qe[:, mech.e_slices[name]])  # (n, k, s, s)
        for i in range(link.n_e):
            sub = _rotate(dMe[:, i], R)[:, keep][:, :, keep]
            dM[:, idx[3 + i], g[:, None], g[None, :]] += sub
    return dM


def stiffness_matrix(mech: Mechanism) -> np.ndarray:
    """``K`` ``(n_e, n_e)`` [N/m] of the elastic coordinates (eqs. 2.15-2.22); read-only."""
    return mech.stiffness


def gravity_forces(mech: Mechanism, q_a, q_e, q_p, gravity, payload: float = 0.0) -> np.ndarray:
    """Generalized gravity forces ``Q_g = -dV_g/dq``, shape ``(n, N)`` (eqs. 2.30-2.33).

    ``V_g = -sum_j m_j g.(r_A,j + R(theta_j) c_j(q_e)) - m_tool g.X`` with ``c_j`` the first
    moment of :meth:`LinkModel.first_moment` and ``g`` the gravitational acceleration vector
    ``gravity`` (2,) [m/s^2] (the thesis's case default is ``(0, +9.81)``, see docs/thesis_account.md).
    Eq. 2.32 prints the special case ``g = (0, -g)`` for the rigid part only.
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    payload = _tool(payload)
    gv = np.asarray(gravity, dtype=float)
    if gv.shape != (2,):
        raise InputError("gravity", f"expected a (2,) vector [m/s^2], got shape {gv.shape}")
    n = qa.shape[0]
    Q = np.zeros((n, mech.n_q))
    for name in LINK_NAMES:
        link, idx = mech.link(name), mech.link_index[name]
        m = link.mass
        th = _frame_angle(name, qa, qp)
        R = rotation(th)
        c = link.first_moment(qe[:, mech.e_slices[name]])  # (n, 2)
        if idx[0] >= 0:
            Q[:, idx[0]] += m * gv[0]
            Q[:, idx[1]] += m * gv[1]
        Rd = R @ _DR
        Q[:, idx[2]] += m * np.einsum("i,nij,nj->n", gv, Rd, c)
        # d c / d q_e = Phibar
        Q[:, idx[3:]] += m * np.einsum("i,nij,jk->nk", gv, R, link.phi_int)
    p = mech.p_slice.start
    Q[:, p + 6] += payload * gv[0]
    Q[:, p + 7] += payload * gv[1]
    return Q


# ----------------------------------------------------------------------------- modal mass
def frequency_mass_matrix(
    mech: Mechanism, q_a, q_e, q_p, payload: float = 0.0, *,
    J_e: np.ndarray | None = None, singular_tol: float = DEFAULT_SINGULAR_TOL,
) -> np.ndarray:
    """``M_freq = M_ee + J_e^T M_pe + M_ep J_e + J_e^T M_pp J_e``, eq. (2.104); ``(n, n_e, n_e)``.

    The kinetic energy with locked actuators (``qd_a = 0``, eq. 2.100) after eliminating the
    passive rates with ``qd_p = J_e qd_e`` (eq. 2.102).  Computed link by link as
    ``sum_j T_j^T M_R,j T_j`` (``T_j`` maps ``qd_e`` to the link's coordinate rates), which
    equals eq. 2.104 with the full matrix of :func:`inertia_matrix` (checked in the tests) but
    never forms the ``N x N`` matrix.  ``J_e`` may be passed if already known.
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    payload = _tool(payload)
    if J_e is None:
        _, J_e = dependent_jacobians(mech, qa, qe, qp, singular_tol=singular_tol)
    n, ne = qa.shape[0], mech.n_e
    Mf = np.zeros((n, ne, ne))
    for name in LINK_NAMES:
        link, idx = mech.link(name), mech.link_index[name]
        es = mech.e_slices[name]
        Mj = link.mass_matrix(qe[:, es])
        if idx[0] < 0:
            # proximal link: base fixed, theta = q_a locked; only its own q_e moves and the
            # (theta, q_e) block is unaffected by the rotation of eq. 2.25
            Mf[:, es, es] += Mj[:, 3:, 3:]
            continue
        Mj = _rotate(Mj, rotation(_frame_angle(name, qa, qp)))
        p0 = idx[0] - mech.p_slice.start
        T = np.zeros((n, link.size, ne))
        T[:, 0:3, :] = J_e[:, p0:p0 + 3, :]
        T[:, 3 + np.arange(link.n_e), np.arange(es.start, es.stop)] = 1.0
        Mf += np.einsum("nai,nab,nbj->nij", T, Mj, T, optimize=True)
    if payload:
        Jx = J_e[:, 6:8, :]
        Mf += payload * np.einsum("nai,naj->nij", Jx, Jx)
    return 0.5 * (Mf + np.swapaxes(Mf, 1, 2))
