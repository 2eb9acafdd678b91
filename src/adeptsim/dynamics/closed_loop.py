"""Reduced dynamics of the closed-loop elastodynamic model (eqs. 2.37-2.45): ``M*`` and ``H*``.

The loop closure it eliminates (passive coordinates, closure Jacobians, convective terms) is
:mod:`adeptsim.dynamics.closure`; the end-effector motion of the deformed mechanism is
:mod:`adeptsim.dynamics.end_effector`.

Reduced equations of motion
---------------------------
The open-loop Lagrange equations of the assembled links (eqs. 2.23-2.37) in the coordinates
``q = (q_a, q_e, q_p)`` of :mod:`adeptsim.model.mechanism` are::

    M(q) qdd + c(q, qd) + K_tot q - Q_g(q) = Gamma + Psi_q^T lambda

with ``c = Mdot qd - 1/2 d(qd^T M qd)/dq`` the Coriolis/centrifugal vector (eqs. 2.26-2.28),
``Q_g`` the gravity forces (eqs. 2.30-2.33, :func:`~adeptsim.model.assembly.gravity_forces`),
``K_tot`` acting on ``q_e`` only and ``Gamma = (tau, 0, 0)`` (section 2.1.7: the elastic and
passive coordinates are not actuated).  The loop closure ``Psi(q) = 0`` (eqs. 2.86-2.89) gives
``A qd_p + B qd_e + C qd_a = 0`` (eq. 2.92), hence the velocity transformation::

    qd = T qd_i,   qd_i = (qd_a, qd_e),   T = [[I, 0], [0, I], [J_a, J_e]]  (22 x 14)
    qdd = T qdd_i + (0, 0, gamma),         gamma = -A^-1 (d^2 Psi / dq^2)[qd, qd]

(eqs. 2.96-2.97; ``J_a = -A^-1 C``, ``J_e = -A^-1 B``).  Since ``Psi_q T = 0``, premultiplying
by ``T^T`` removes the multipliers (this is eqs. 2.39-2.44 written compactly: the printed
eq. 2.41 puts ``A^-T`` where the elimination gives ``J^T = -(A^-1 [C B])^T``, and the printed
``H*`` of eq. 2.45 keeps only the ``Jdot`` terms)::

    M* qdd_i + H* + (0, K q_e) = (tau, 0)                                       (eq. 2.45)
    M* = T^T M T                                                                 (eq. 2.44)
    H* = T^T (M (0, 0, gamma) + c - Q_g)

so ``M*_aa = M_aa + J_a^T M_pa + M_ap J_a + J_a^T M_pp J_a`` etc. exactly as eq. 2.44, and
``H*`` contains the Coriolis/centrifugal forces of every link, the convective passive
accelerations and gravity.  The payload is a point mass on ``(x, y)`` (no Coriolis term,
footnote 5).  ``M*_ee`` at rest equals ``M_freq`` of eq. 2.104 (used by the modal analysis).

Link-level evaluation
---------------------
``c`` is never formed from the ``N^3`` gradient of :func:`~adeptsim.model.assembly.inertia_gradient`
(used only in the tests).  Each link's rotated matrix ``M_R,j = R_j M_j(q_e) R_j^T`` depends
on its frame angle ``theta_j`` and its own ``q_e`` only, so with ``w = R_j^T qd_j`` (base
velocity in the floating frame) and ``Shat = blockdiag(S, 0)``, ``S = [[0, -1], [1, 0]]``::

    c_j = R_j [ thetad (Shat M_j w + M_j Shat^T w) + (sum_i qd_e,i dM_j/dq_e,i) w
                - (0, 0, w^T Shat M_j w, 1/2 w^T dM_j/dq_e,i w) ]

and ``M*``, ``H*`` are sums of ``T_j^T (.) T_j`` over the links, ``T_j`` the rows of ``T``
belonging to the link's coordinates.  Everything is batched over configurations (axis 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from adeptsim.dynamics.closure import _arr, _convective, _jacobians, _singular_at, _solve_closure
from adeptsim.errors import InputError
from adeptsim.model.mechanism import DEFAULT_SINGULAR_TOL, LINK_NAMES, N_A, N_P, Mechanism

__all__ = [
    "ReducedTerms",
    "reduced_dynamics",
    "CHUNK",
    "ENGINE",
]

#: Configurations evaluated per vectorised batch (bounds memory to a few tens of MB).
CHUNK = 4096

try:  # the compiled evaluation of the rigid-motion terms and the elastic end-effector motion
    from adeptsim.dynamics import _engine
except ImportError:  # pragma: no cover - depends on the build
    _engine = None

#: ``"c"``: :func:`reduced_dynamics` of an undeformed mechanism and
#: :func:`~adeptsim.dynamics.end_effector.end_effector_motion` run in the compiled engine
#: (``engine/*.c``, a second implementation of the formulas of this module, of
#: :mod:`~adeptsim.dynamics.closure` and :mod:`~adeptsim.dynamics.end_effector`, checked against
#: them in ``tests/test_dynamics.py``); ``"numpy"``: the numpy code only.
ENGINE = "c" if _engine is not None else "numpy"


@lru_cache(maxsize=64)
def _link_table(mech: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    """The constant link data the compiled engine reads (layout in ``engine/geometry.c``); one per
    mechanism (a mechanism is immutable)."""
    li, ld = [], []
    for name in LINK_NAMES:
        link = mech.link(name)
        k = link.n_e
        li.append((k, mech.e_slices[name].start))
        dM = link.mass_matrix_gradient(None) if k else np.zeros((0, 3 + k, 3 + k))
        ld.append(np.concatenate([[link.mass, link.length], np.ravel(link.mass_matrix(None)), np.ravel(dM),
                                  np.ravel(link.tip), np.ravel(link.phi_int)]))
    return np.asarray(li, dtype=np.int64), np.ascontiguousarray(np.concatenate(ld))


def _rigid_reduced_c(mech, qa, qp, qda, payload, gravity, singular_tol, closure_terms=True) -> ReducedTerms:
    n, ni = qa.shape[0], N_A + mech.n_e
    li, ld = _link_table(mech)
    g = (0.0, 0.0) if gravity is None else tuple(float(x) for x in np.asarray(gravity, dtype=float))
    par = np.array([mech.robot.base_offset, payload, g[0], g[1], singular_tol, float(gravity is not None)])
    M, H = np.empty((n, ni, ni)), np.empty((n, ni))
    if closure_terms:
        J, gamma, qd_p = np.empty((n, 8, ni)), np.empty((n, 8)), np.empty((n, 8))
    else:
        J = gamma = qd_p = np.empty(0)
    bad = _engine.rigid_terms(np.ascontiguousarray(qa), np.ascontiguousarray(qda), np.ascontiguousarray(qp),
                              li, ld, par, mech.n_e, M, H, J, gamma, qd_p)
    if bad >= 0:
        _singular_at(mech, qa, np.zeros((n, mech.n_e)), qp, bad, singular_tol)
    if not closure_terms:
        return ReducedTerms(M, H, None, None, None)
    return ReducedTerms(M, H, J, gamma, qd_p)


@dataclass(frozen=True)
class ReducedTerms:
    """Reduced model at ``n`` configurations (eqs. 2.44-2.45); ``n_i = 2 + n_e``.

    M : ``(n, n_i, n_i)`` ``M*`` [kg, kg m, kg m^2].
    H : ``(n, n_i)`` ``H*`` without the elastic force ``K q_e`` [N, N m].
    J : ``(n, 8, n_i)`` ``[J_a, J_e]`` (``qd_p = J qd_i``).
    gamma : ``(n, 8)`` convective passive accelerations (``qdd_p = J qdd_i + gamma``).
    qd_p : ``(n, 8)`` passive rates.
    ``J``, ``gamma`` and ``qd_p`` are ``None`` when :func:`reduced_dynamics` was asked for
    ``M*`` and ``H*`` only (``closure_terms=False``).
    """

    M: np.ndarray
    H: np.ndarray
    J: np.ndarray
    gamma: np.ndarray
    qd_p: np.ndarray


@dataclass(frozen=True)
class _Config:
    """Configuration-dependent part of the reduced model of ``n`` configurations."""

    q_a: np.ndarray
    q_e: np.ndarray
    q_p: np.ndarray
    w: list                # closure columns (see the loop-closure section)
    J: np.ndarray
    M: np.ndarray          # M* (n, n_i, n_i)
    Hg: np.ndarray         # -T^T Q_g (n, n_i)
    links: tuple           # per link: (proximal, cols/e_idx, p0, Mj, dMj, c, s, PR)
    payload: float


def _gravity(mech, q_a, q_e, q_p, J, gravity, payload) -> np.ndarray:
    """``-T^T Q_g`` ``(n, n_i)``: the gravity part of ``H*`` (eqs. 2.30-2.33 reduced with eq.
    2.44's ``T``), from the per-link terms of :func:`adeptsim.model.assembly.gravity_forces`
    (``Q = -dV_g/dq``, ``V_g = -sum_j m_j g.(r_A,j + R_j c_j(q_e)) - m_tool g.X``) written with
    the frame angles' cosines and sines."""
    n, ni = q_a.shape[0], N_A + mech.n_e
    g = np.asarray(gravity, dtype=float)
    Q = np.zeros((n, ni + N_P))
    for name in LINK_NAMES:
        link, idx = mech.link(name), mech.link_index[name]
        m, es = link.mass, mech.e_slices[name]
        th = q_a[:, idx[2]] if idx[0] < 0 else q_p[:, idx[2] - ni]
        c, sn = np.cos(th), np.sin(th)
        cm = q_e[:, es] @ link.phi_int.T                  # first moment (eq. 2.31): (l/2, 0) + Phibar q_e
        cm[:, 0] += 0.5 * link.length
        if idx[0] >= 0:
            Q[:, idx[0]] += m * g[0]
            Q[:, idx[1]] += m * g[1]
        # d/dtheta (g . R c) = g . R S c
        Q[:, idx[2]] += m * (g[0] * (-c * cm[:, 1] - sn * cm[:, 0]) + g[1] * (-sn * cm[:, 1] + c * cm[:, 0]))
        gl = np.stack([g[0] * c + g[1] * sn, -g[0] * sn + g[1] * c], axis=1)   # R^T g  (n, 2)
        Q[:, N_A + es.start:N_A + es.stop] += m * (gl @ link.phi_int)
    Q[:, ni + 6] += payload * g[0]
    Q[:, ni + 7] += payload * g[1]
    return -(Q[:, :ni] + np.einsum("npi,np->ni", J, Q[:, ni:]))


def _link_matrices(link, qe_j, rigid):
    """Local mass matrix and its gradient (eqs. 2.10-2.14): constant ``(s, s)``, ``(k, s, s)``
    on the undeformed links (``rigid``), else batched over the configurations."""
    if rigid:
        return link.mass_matrix(None), (link.mass_matrix_gradient(None) if link.n_e else None)
    return link.mass_matrix(qe_j), (link.mass_matrix_gradient(qe_j) if link.n_e else None)


def _configuration(mech, q_a, q_e, q_p, payload, gravity, singular_tol) -> _Config:
    n, ne = q_a.shape[0], mech.n_e
    ni = N_A + ne
    rigid = not np.any(q_e)
    w, J = _jacobians(mech, q_a, q_e, q_p, singular_tol)
    Ms = np.zeros((n, ni, ni))
    links = []
    for name in LINK_NAMES:
        link, idx = mech.link(name), mech.link_index[name]
        es = mech.e_slices[name]
        e_sl = slice(N_A + es.start, N_A + es.stop)        # own q_e in q_i
        Mj, dMj = _link_matrices(link, q_e[:, es], rigid)   # local frame
        proximal = idx[0] < 0
        th = q_a[:, idx[2]] if proximal else q_p[:, idx[2] - ni]
        c, sn = np.cos(th), np.sin(th)
        if proximal:
            # T_j: theta -> q_a[leg], q_e -> own q_e; (x_A, y_A) fixed.  R_j leaves these rows alone.
            a = idx[2]
            Ms[:, a, a] += Mj[..., 2, 2]
            Ms[:, a, e_sl] += Mj[..., 2, 3:]
            Ms[:, e_sl, a] += Mj[..., 3:, 2]
            Ms[:, e_sl, e_sl] += Mj[..., 3:, 3:]
            links.append((True, (a, e_sl), None, Mj, dMj, c, sn, None))
            continue
        # distal link: rows (x_A, y_A, theta) of T_j are the J rows of (x_i2, y_i2, q_i2)
        p0 = idx[0] - ni
        Jx, Jy = J[:, p0], J[:, p0 + 1]
        PR = np.stack([c[:, None] * Jx + sn[:, None] * Jy, -sn[:, None] * Jx + c[:, None] * Jy, J[:, p0 + 2]],
                      axis=2)                             # T_b^T R_j  (n, n_i, 3)
        Ms += (PR @ Mj[..., :3, :3]) @ np.swapaxes(PR, 1, 2)
        cross = PR @ Mj[..., :3, 3:]                      # (n, n_i, k)
        Ms[:, :, e_sl] += cross
        Ms[:, e_sl, :] += np.swapaxes(cross, 1, 2)
        Ms[:, e_sl, e_sl] += Mj[..., 3:, 3:]
        links.append((False, e_sl, p0, Mj, dMj, c, sn, PR))
    if payload:
        Jx = J[:, 6:8, :]
        Ms += payload * np.swapaxes(Jx, 1, 2) @ Jx
    Hg = np.zeros((n, ni)) if gravity is None else _gravity(mech, q_a, q_e, q_p, J, gravity, payload)
    Ms = 0.5 * (Ms + np.swapaxes(Ms, 1, 2))
    return _Config(q_a, q_e, q_p, w, J, Ms, Hg, tuple(links), payload)


def _mv(Mj, x):
    """``M x`` for a constant ``(s, s)`` or batched ``(n, s, s)`` ``M`` and ``x`` ``(n, nv, s)``."""
    return x @ Mj.T if Mj.ndim == 2 else np.einsum("nij,nvj->nvi", Mj, x)


def _velocity_forces(mech, cfg: _Config, qd_i):
    """Velocity-quadratic part of ``H*`` for velocity sets ``qd_i (n, nv, n_i)``.

    Returns ``H_v (n, nv, n_i)``, ``qd_p (n, nv, 8)`` and ``gamma (n, nv, 8)``.
    """
    n, nv, ni = qd_i.shape
    J = cfg.J
    qd_p = (J[:, None, :, :] @ qd_i[..., None])[..., 0]
    w = _convective(mech, cfg.q_a, cfg.q_e, cfg.q_p, qd_i[..., :N_A], qd_i[..., N_A:], qd_p)
    gamma = -np.swapaxes(_solve_closure(cfg.w, np.swapaxes(w, 1, 2)), 1, 2)
    Hv = np.zeros((n, nv, ni))
    for proximal, cols, p0, Mj, dMj, c, sn, PR in cfg.links:
        sz = Mj.shape[-1]
        # w = R_j^T qd_j: link rates with the base velocity in the floating frame (eq. 2.25)
        wl = np.zeros((n, nv, sz))
        wa = np.zeros((n, nv, sz))                        # R_j^T (convective accelerations)
        cc, ss = c[:, None], sn[:, None]
        if proximal:
            a, e_sl = cols
            wl[..., 2] = qd_i[..., a]
            wl[..., 3:] = qd_i[..., e_sl]
        else:
            vx, vy = qd_p[..., p0], qd_p[..., p0 + 1]
            wl[..., 0], wl[..., 1], wl[..., 2] = cc * vx + ss * vy, -ss * vx + cc * vy, qd_p[..., p0 + 2]
            wl[..., 3:] = qd_i[..., cols]
            gx, gy = gamma[..., p0], gamma[..., p0 + 1]
            wa[..., 0], wa[..., 1], wa[..., 2] = cc * gx + ss * gy, -ss * gx + cc * gy, gamma[..., p0 + 2]
        Mw = _mv(Mj, wl)
        ShMw = np.zeros_like(wl)
        ShMw[..., 0], ShMw[..., 1] = -Mw[..., 1], Mw[..., 0]          # Shat M w
        StW = np.zeros_like(wl)
        StW[..., 0], StW[..., 1] = wl[..., 1], -wl[..., 0]            # Shat^T w
        g = wl[..., 2:3] * (ShMw + _mv(Mj, StW))
        if dMj is not None:
            if dMj.ndim == 3:
                dMw = np.einsum("kij,nvj->nvki", dMj, wl)                 # (n, nv, k, s): dM_i w
            else:
                dMw = np.einsum("nkij,nvj->nvki", dMj, wl)
            g += np.einsum("nvk,nvki->nvi", wl[..., 3:], dMw)
            g[..., 3:] -= 0.5 * np.einsum("nvki,nvi->nvk", dMw, wl)
        g[..., 2] -= np.sum(wl * ShMw, axis=-1)
        fl = g + _mv(Mj, wa)                              # link force, floating frame (before R_j)
        if proximal:
            Hv[..., a] += fl[..., 2]
            Hv[..., e_sl] += fl[..., 3:]
        else:
            Hv += np.einsum("nia,nva->nvi", PR, fl[..., :3])
            Hv[..., cols] += fl[..., 3:]
    if cfg.payload:
        Jx = J[:, None, 6:8, :]
        Hv += cfg.payload * (np.swapaxes(Jx, 2, 3) @ gamma[..., 6:8, None])[..., 0]
    return Hv, qd_p, gamma


def _prep(mech, q_a, q_e, q_p, qd_a, qd_e, payload):
    qa = _arr(q_a, N_A, "q_a")
    n = qa.shape[0]
    qe = np.zeros((n, mech.n_e)) if q_e is None else _arr(q_e, mech.n_e, "q_e", n)
    qp = _arr(q_p, N_P, "q_p", n)
    qda = _arr(qd_a, N_A, "qd_a", n)
    qde = np.zeros((n, mech.n_e)) if qd_e is None else _arr(qd_e, mech.n_e, "qd_e", n)
    m = float(payload)
    if not m >= 0.0:
        raise InputError("payload", f"must be >= 0 kg, got {payload!r}")
    return qa, qe, qp, qda, qde, m


def reduced_dynamics(
    mech: Mechanism, q_a, q_e, q_p, qd_a, qd_e=None, *, payload: float = 0.0, gravity=None,
    singular_tol: float = DEFAULT_SINGULAR_TOL, chunk: int = CHUNK, closure_terms: bool = True,
) -> ReducedTerms:
    """``M*`` and ``H*`` of the closed-loop model, eqs. (2.44)-(2.45) (see the module docstring).

    Parameters
    ----------
    mech:
        :func:`~adeptsim.model.mechanism.build_mechanism` of the robot.
    q_a ``(n, 2)`` [rad], q_e ``(n, n_e)`` [m] or ``None`` (undeformed), q_p ``(n, 8)``:
        A configuration that closes the loops (``q_p`` from
        :func:`~adeptsim.model.mechanism.solve_passive` or :func:`~adeptsim.dynamics.closure.rigid_passive`).
    qd_a ``(n, 2)`` [rad/s], qd_e ``(n, n_e)`` [m/s] or ``None`` (zero):
        Independent rates.
    payload:
        Point mass on the end effector [kg].
    gravity:
        Gravitational acceleration ``(2,)`` [m/s^2] or ``None`` (no gravity).
    closure_terms:
        Also return the closure Jacobian ``J``, ``gamma`` and ``qd_p`` (else ``None``: the
        linearised model needs ``M*`` and ``H*`` only, and the compiled engine then stores
        neither).

    Raises :class:`ReachError` at a type II singularity (``A`` singular).
    """
    qa, qe, qp, qda, qde, m = _prep(mech, q_a, q_e, q_p, qd_a, qd_e, payload)
    if ENGINE == "c" and not np.any(qe) and not np.any(qde):
        return _rigid_reduced_c(mech, qa, qp, qda, m, gravity, singular_tol, closure_terms)
    parts = []
    for s in range(0, qa.shape[0], chunk):
        sl = slice(s, s + chunk)
        cfg = _configuration(mech, qa[sl], qe[sl], qp[sl], m, gravity, singular_tol)
        qd_i = np.concatenate([qda[sl], qde[sl]], axis=1)[:, None, :]
        Hv, qd_p, gamma = _velocity_forces(mech, cfg, qd_i)
        parts.append((cfg.M, Hv[:, 0] + cfg.Hg, cfg.J, gamma[:, 0], qd_p[:, 0]))
    red = ReducedTerms(*(np.concatenate(p, axis=0) for p in zip(*parts)))
    return red if closure_terms else ReducedTerms(red.M, red.H, None, None, None)
