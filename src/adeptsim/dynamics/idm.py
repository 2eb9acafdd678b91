"""Closed-loop elastodynamic model (eqs. 2.37-2.45) and inverse dynamic model (eqs. 2.49-2.50).

Reduced equations of motion
---------------------------
The open-loop Lagrange equations of the assembled links (eqs. 2.23-2.37) in the coordinates
``q = (q_a, q_e, q_p)`` of :mod:`adeptsim.model.mechanism` are::

    M(q) qdd + c(q, qd) + K_tot q - Q_g(q) = Gamma + Psi_q^T lambda

with ``c = Mdot qd - 1/2 d(qd^T M qd)/dq`` the Coriolis/centrifugal vector (eqs. 2.26-2.28),
``Q_g`` the gravity forces (eqs. 2.30-2.33, :func:`~adeptsim.model.mechanism.gravity_forces`),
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
``c`` is never formed from the ``N^3`` gradient of :func:`~adeptsim.model.mechanism.inertia_gradient`
(used only in the tests).  Each link's rotated matrix ``M_R,j = R_j M_j(q_e) R_j^T`` depends
on its frame angle ``theta_j`` and its own ``q_e`` only, so with ``w = R_j^T qd_j`` (base
velocity in the floating frame) and ``Shat = blockdiag(S, 0)``, ``S = [[0, -1], [1, 0]]``::

    c_j = R_j [ thetad (Shat M_j w + M_j Shat^T w) + (sum_i qd_e,i dM_j/dq_e,i) w
                - (0, 0, w^T Shat M_j w, 1/2 w^T dM_j/dq_e,i w) ]

and ``M*``, ``H*`` are sums of ``T_j^T (.) T_j`` over the links, ``T_j`` the rows of ``T``
belonging to the link's coordinates.  Everything is batched over configurations (axis 0).

Inverse dynamic model with a perfect joint controller (chapter 4)
-----------------------------------------------------------------
``q_a(t)`` is the rigid inverse kinematics of the desired trajectory; ``q_e`` follows from the
elastic rows (eq. 2.49)::

    M*_ee qdd_e + C_d qd_e + K q_e = -(M*_ea qdd_a + H*_e)
    tau = M*_aa qdd_a + M*_ae qdd_e + H*_a                                       (eq. 2.50)

``C_d`` is an optional modal damping matrix (:func:`modal_damping`).  Two formulations:

* **linearised (default)**: ``M*``, ``H*`` are evaluated along the rigid motion
  (``q_e = 0``, ``qd_e = 0``, passive coordinates from the rigid kinematics): a linear
  time-varying (LTV) system in ``q_e`` with all coefficients precomputed, vectorised over the
  samples, and integrated by :func:`~adeptsim.dynamics.integrators.newmark_ltv`.  It drops
  the terms of order ``q_e`` relative to the rigid-body terms (relative size ``|q_e| / l``,
  about 1e-4 here) and the gyroscopic terms linear in ``qd_e``.
* **nonlinear** (``nonlinear=True``): the full ``M*(q_a, q_e)``, ``H*(q_a, q_e, qd_a, qd_e)``
  with the passive coordinates of the deformed mechanism (elastic geometric model,
  :func:`~adeptsim.model.mechanism.solve_passive`).  The implicit Newmark equations are
  solved by a fixed-point iteration over the whole time history (waveform relaxation): the
  nonlinear remainder ``R = (M*_ee(q) - M0_ee) qdd_e + (M*_ea(q) - M0_ea) qdd_a + H*_e(q, qd) -
  H0_e`` of the previous iterate is moved to the right-hand side of the linearised system and
  the LTV system is solved again.  Its fixed point satisfies the Newmark relations and the full
  nonlinear equation at every node, i.e. it is the Newmark solution with Newton iterations;
  the iteration stops when ``q_e`` changes by less than ``NONLINEAR_TOL`` relative.

On the thesis sets the two differ by about 0.1 % in peak torque and peak deflection and by
up to 2 % in the residual vibration amplitude (``tests/test_dynamics.py`` holds them to 0.5 %,
0.5 % and 5 %), far below the deviations from the thesis, so the linearised model (ten times
faster) is the default.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from adeptsim.errors import InputError
from adeptsim.model import mechanism as mm
from adeptsim.model.mechanism import DEFAULT_SINGULAR_TOL, LINK_NAMES, N_A, N_P, Mechanism

__all__ = [
    "ReducedTerms",
    "reduced_dynamics",
    "convective_closure",
    "rigid_passive",
    "static_equilibrium",
    "modal_damping",
    "IdmResult",
    "inverse_dynamics",
    "CHUNK",
    "NONLINEAR_TOL",
    "NONLINEAR_MAX_ITER",
]

#: Configurations evaluated per vectorised batch (bounds memory to a few tens of MB).
CHUNK = 4096
#: Relative change of ``q_e`` (max norm) that ends the nonlinear fixed-point iteration.
NONLINEAR_TOL = 1e-10
#: Iteration limit of the nonlinear fixed-point iteration.
NONLINEAR_MAX_ITER = 20

_S = np.array([[0.0, -1.0], [1.0, 0.0]])  # R(theta)^T dR/dtheta


@dataclass(frozen=True)
class ReducedTerms:
    """Reduced model at ``n`` configurations (eqs. 2.44-2.45); ``n_i = 2 + n_e``.

    M : ``(n, n_i, n_i)`` ``M*`` [kg, kg m, kg m^2].
    H : ``(n, n_i)`` ``H*`` without the elastic force ``K q_e`` [N, N m].
    J : ``(n, 8, n_i)`` ``[J_a, J_e]`` (``qd_p = J qd_i``).
    gamma : ``(n, 8)`` convective passive accelerations (``qdd_p = J qdd_i + gamma``).
    qd_p : ``(n, 8)`` passive rates.
    """

    M: np.ndarray
    H: np.ndarray
    J: np.ndarray
    gamma: np.ndarray
    qd_p: np.ndarray


def _arr(x, width, name, n=None):
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width or (n is not None and a.shape[0] != n):
        raise InputError(name, f"expected shape ({'n' if n is None else n}, {width}), got {np.shape(x)}")
    return a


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


def _jacobians(mech, q_a, q_e, q_p, singular_tol):
    A, B, C = mm.closure_jacobians(mech, q_a, q_e, q_p)
    mm.check_singular(A, singular_tol, q_p)
    J = -np.linalg.solve(A, np.concatenate([C, B], axis=2))
    return A, J


@dataclass(frozen=True)
class _Config:
    """Configuration-dependent part of the reduced model of ``n`` configurations."""

    q_a: np.ndarray
    q_e: np.ndarray
    q_p: np.ndarray
    A: np.ndarray
    J: np.ndarray
    M: np.ndarray          # M* (n, n_i, n_i)
    Hg: np.ndarray         # -T^T Q_g (n, n_i)
    links: tuple           # per link: (proximal, cols/e_idx, p0, Mj, dMj, c, s, PR)
    tool_mass: float


def _configuration(mech, q_a, q_e, q_p, tool_mass, gravity, singular_tol) -> _Config:
    n, ne = q_a.shape[0], mech.n_e
    ni = N_A + ne
    A, J = _jacobians(mech, q_a, q_e, q_p, singular_tol)
    Ms = np.zeros((n, ni, ni))
    links = []
    for name in LINK_NAMES:
        link, idx = mech.link(name), mech.link_index[name]
        es = mech.e_slices[name]
        e_idx = np.arange(N_A + es.start, N_A + es.stop)       # own q_e in q_i
        qe_j = q_e[:, es]
        Mj = link.mass_matrix(qe_j)                       # (n, s, s), local frame (eqs. 2.10-2.14)
        dMj = link.mass_matrix_gradient(qe_j) if link.n_e else None   # (n, k, s, s)
        proximal = idx[0] < 0
        th = q_a[:, idx[2]] if proximal else q_p[:, idx[2] - ni]
        c, sn = np.cos(th), np.sin(th)
        if proximal:
            # T_j: theta -> q_a[leg], q_e -> own q_e; (x_A, y_A) fixed.  R_j leaves these rows alone.
            cols = np.concatenate([[idx[2]], e_idx])
            Ms[:, cols[:, None], cols[None, :]] += Mj[:, 2:, 2:]
            links.append((True, cols, None, Mj, dMj, c, sn, None))
            continue
        # distal link: rows (x_A, y_A, theta) of T_j are the J rows of (x_i2, y_i2, q_i2)
        p0 = idx[0] - ni
        Rb = np.zeros((n, 3, 3))
        Rb[:, 0, 0], Rb[:, 0, 1], Rb[:, 1, 0], Rb[:, 1, 1], Rb[:, 2, 2] = c, -sn, sn, c, 1.0
        PR = np.swapaxes(J[:, p0:p0 + 3, :], 1, 2) @ Rb   # T_b^T R_j  (n, n_i, 3)
        Ms += PR @ Mj[:, :3, :3] @ np.swapaxes(PR, 1, 2)
        cross = PR @ Mj[:, :3, 3:]                        # (n, n_i, k)
        Ms[:, :, e_idx] += cross
        Ms[:, e_idx, :] += np.swapaxes(cross, 1, 2)
        Ms[:, e_idx[:, None], e_idx[None, :]] += Mj[:, 3:, 3:]
        links.append((False, e_idx, p0, Mj, dMj, c, sn, PR))
    if tool_mass:
        Jx = J[:, 6:8, :]
        Ms += tool_mass * np.swapaxes(Jx, 1, 2) @ Jx
    Hg = np.zeros((n, ni))
    if gravity is not None:
        Q = mm.gravity_forces(mech, q_a, q_e, q_p, gravity, tool_mass)
        Hg -= Q[:, :ni] + (np.swapaxes(J, 1, 2) @ Q[:, ni:, None])[:, :, 0]
    Ms = 0.5 * (Ms + np.swapaxes(Ms, 1, 2))
    return _Config(q_a, q_e, q_p, A, J, Ms, Hg, tuple(links), tool_mass)


def _velocity_forces(mech, cfg: _Config, qd_i):
    """Velocity-quadratic part of ``H*`` for velocity sets ``qd_i (n, nv, n_i)``.

    Returns ``H_v (n, nv, n_i)``, ``qd_p (n, nv, 8)`` and ``gamma (n, nv, 8)``.
    """
    n, nv, ni = qd_i.shape
    J = cfg.J
    qd_p = (J[:, None, :, :] @ qd_i[..., None])[..., 0]
    w = _convective(mech, cfg.q_a, cfg.q_e, cfg.q_p, qd_i[..., :N_A], qd_i[..., N_A:], qd_p)
    gamma = -np.swapaxes(np.linalg.solve(cfg.A, np.swapaxes(w, 1, 2)), 1, 2)
    Hv = np.zeros((n, nv, ni))
    for proximal, cols, p0, Mj, dMj, c, sn, PR in cfg.links:
        sz = Mj.shape[-1]
        # w = R_j^T qd_j: link rates with the base velocity in the floating frame (eq. 2.25)
        wl = np.zeros((n, nv, sz))
        wa = np.zeros((n, nv, sz))                        # R_j^T (convective accelerations)
        cc, ss = c[:, None], sn[:, None]
        if proximal:
            wl[..., 2:] = qd_i[..., cols]
        else:
            vx, vy = qd_p[..., p0], qd_p[..., p0 + 1]
            wl[..., 0], wl[..., 1], wl[..., 2] = cc * vx + ss * vy, -ss * vx + cc * vy, qd_p[..., p0 + 2]
            wl[..., 3:] = qd_i[..., cols]
            gx, gy = gamma[..., p0], gamma[..., p0 + 1]
            wa[..., 0], wa[..., 1], wa[..., 2] = cc * gx + ss * gy, -ss * gx + cc * gy, gamma[..., p0 + 2]
        Mb = Mj[:, None, :, :]
        Mw = (Mb @ wl[..., None])[..., 0]
        ShMw = np.zeros_like(wl)
        ShMw[..., 0], ShMw[..., 1] = -Mw[..., 1], Mw[..., 0]          # Shat M w
        StW = np.zeros_like(wl)
        StW[..., 0], StW[..., 1] = wl[..., 1], -wl[..., 0]            # Shat^T w
        g = wl[..., 2:3] * (ShMw + (Mb @ StW[..., None])[..., 0])
        if dMj is not None:
            dMw = (dMj[:, None] @ wl[:, :, None, :, None])[..., 0]      # (n, nv, k, s): dM_i w
            g += (wl[..., None, 3:] @ dMw)[..., 0, :]
            g[..., 3:] -= 0.5 * (dMw @ wl[..., None])[..., 0]
        g[..., 2] -= np.sum(wl * ShMw, axis=-1)
        fl = g + (Mb @ wa[..., None])[..., 0]             # link force, floating frame (before R_j)
        if proximal:
            Hv[..., cols] += fl[..., 2:]
        else:
            Hv += (PR[:, None] @ fl[..., :3, None])[..., 0]
            Hv[..., cols] += fl[..., 3:]
    if cfg.tool_mass:
        Jx = J[:, None, 6:8, :]
        Hv += cfg.tool_mass * (np.swapaxes(Jx, 2, 3) @ gamma[..., 6:8, None])[..., 0]
    return Hv, qd_p, gamma


def _prep(mech, q_a, q_e, q_p, qd_a, qd_e, tool_mass):
    qa = _arr(q_a, N_A, "q_a")
    n = qa.shape[0]
    qe = np.zeros((n, mech.n_e)) if q_e is None else _arr(q_e, mech.n_e, "q_e", n)
    qp = _arr(q_p, N_P, "q_p", n)
    qda = _arr(qd_a, N_A, "qd_a", n)
    qde = np.zeros((n, mech.n_e)) if qd_e is None else _arr(qd_e, mech.n_e, "qd_e", n)
    m = float(tool_mass)
    if not m >= 0.0:
        raise InputError("payload", f"must be >= 0 kg, got {tool_mass!r}")
    return qa, qe, qp, qda, qde, m


def reduced_dynamics(
    mech: Mechanism, q_a, q_e, q_p, qd_a, qd_e=None, *, tool_mass: float = 0.0, gravity=None,
    singular_tol: float = DEFAULT_SINGULAR_TOL, chunk: int = CHUNK,
) -> ReducedTerms:
    """``M*`` and ``H*`` of the closed-loop model, eqs. (2.44)-(2.45) (see the module docstring).

    Parameters
    ----------
    mech:
        :func:`~adeptsim.model.mechanism.build_mechanism` of the robot.
    q_a ``(n, 2)`` [rad], q_e ``(n, n_e)`` [m] or ``None`` (undeformed), q_p ``(n, 8)``:
        A configuration that closes the loops (``q_p`` from
        :func:`~adeptsim.model.mechanism.solve_passive` or :func:`rigid_passive`).
    qd_a ``(n, 2)`` [rad/s], qd_e ``(n, n_e)`` [m/s] or ``None`` (zero):
        Independent rates.
    tool_mass:
        Point mass on the end effector [kg].
    gravity:
        Gravitational acceleration ``(2,)`` [m/s^2] or ``None`` (no gravity).

    Raises :class:`ReachError` at a type II singularity (``A`` singular).
    """
    qa, qe, qp, qda, qde, m = _prep(mech, q_a, q_e, q_p, qd_a, qd_e, tool_mass)
    parts = []
    for s in range(0, qa.shape[0], chunk):
        sl = slice(s, s + chunk)
        cfg = _configuration(mech, qa[sl], qe[sl], qp[sl], m, gravity, singular_tol)
        qd_i = np.concatenate([qda[sl], qde[sl]], axis=1)[:, None, :]
        Hv, qd_p, gamma = _velocity_forces(mech, cfg, qd_i)
        parts.append((cfg.M, Hv[:, 0] + cfg.Hg, cfg.J, gamma[:, 0], qd_p[:, 0]))
    return ReducedTerms(*(np.concatenate(p, axis=0) for p in zip(*parts)))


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


# ----------------------------------------------------------------------------- statics, damping
def static_equilibrium(
    mech: Mechanism, q_a, q_p, *, tool_mass: float, gravity, nonlinear: bool = False,
    tol: float = 1e-14, max_iter: int = 30,
) -> tuple[np.ndarray, np.ndarray]:
    """Elastic coordinates at rest under gravity with the actuators held, ``K q_e = -H*_e``.

    ``H*_e`` at rest is ``-(Q_e + J_e^T Q_p)``: the reduced gravity forces (eqs. 2.30-2.33,
    2.45 with ``qd = 0``), the same load as :func:`adeptsim.model.modal.static_deflection`
    with ``gravity``.  Linear: ``H*_e`` of the undeformed mechanism.  ``nonlinear=True``:
    fixed-point iteration with ``H*_e`` and ``q_p`` of the deformed mechanism.
    Returns ``(q_e (n, n_e), q_p (n, 8))`` (``q_p`` of the deformed mechanism if nonlinear,
    else the input).
    """
    qa = _arr(q_a, N_A, "q_a")
    qp = _arr(q_p, N_P, "q_p", qa.shape[0])
    K = np.asarray(mech.stiffness)
    cho = scipy.linalg.cho_factor(K)
    zero = np.zeros_like(qa)
    red = reduced_dynamics(mech, qa, None, qp, zero, tool_mass=tool_mass, gravity=gravity)
    qe = -scipy.linalg.cho_solve(cho, red.H[:, N_A:].T).T
    if not nonlinear:
        return qe, qp
    qp_d = qp
    for _ in range(max_iter):
        qp_d = mm.solve_passive(mech, qa, qe, qp_d)
        red = reduced_dynamics(mech, qa, qe, qp_d, zero, tool_mass=tool_mass, gravity=gravity)
        new = -scipy.linalg.cho_solve(cho, red.H[:, N_A:].T).T
        done = np.max(np.abs(new - qe)) <= tol * max(np.max(np.abs(new)), 1e-300)
        qe = new
        if done:
            break
    return qe, mm.solve_passive(mech, qa, qe, qp_d)


def modal_damping(mech: Mechanism, M_ee: np.ndarray, damping_ratio: float) -> np.ndarray:
    """Modal damping matrix ``C = M Phi diag(2 zeta omega) Phi^T M`` ``(n_e, n_e)`` [N s/m].

    ``M_ee`` is ``M*_ee`` (= ``M_freq`` of eq. 2.104 with the tool mass) at one configuration
    (the pick pose in :func:`~adeptsim.dynamics.simulate.simulate_cycle`) and ``Phi`` are the
    mass-normalised modes of ``(K - omega^2 M_ee) phi = 0`` (eq. 2.98).  With
    ``Phi^T M Phi = I`` this gives ``Phi^T C Phi = diag(2 zeta omega)``: every mode at that
    configuration gets the damping ratio ``zeta`` (no Rayleigh fit); elsewhere along the
    path the same constant ``C`` is used.  ``zeta = 0`` gives the zero matrix.
    """
    z = float(damping_ratio)
    if not 0.0 <= z < 1.0:
        raise InputError("simulation.damping_ratio", f"must be in [0, 1), got {damping_ratio!r}")
    ne = mech.n_e
    if z == 0.0:
        return np.zeros((ne, ne))
    K = np.asarray(mech.stiffness)
    w2, Phi = scipy.linalg.eigh(K, M_ee)  # Phi^T M Phi = I
    MP = M_ee @ Phi
    return MP @ np.diag(2.0 * z * np.sqrt(w2)) @ MP.T


# ----------------------------------------------------------------------------- IDM
def _reduced_unique(mech, qa, qp, qda, tool_mass, gravity) -> ReducedTerms:
    """:func:`reduced_dynamics` of the rigid motion, evaluated once per run of identical
    configurations (the hold window repeats one configuration at rest)."""
    key = np.concatenate([qa, qp, qda], axis=1)
    new = np.ones(key.shape[0], dtype=bool)
    new[1:] = np.any(key[1:] != key[:-1], axis=1)
    idx = np.cumsum(new) - 1
    red = reduced_dynamics(mech, qa[new], None, qp[new], qda[new], tool_mass=tool_mass, gravity=gravity)
    if new.all():
        return red
    return ReducedTerms(*(arr[idx] for arr in (red.M, red.H, red.J, red.gamma, red.qd_p)))


@dataclass(frozen=True)
class IdmResult:
    """Solution of :func:`inverse_dynamics` on the time grid ``t`` (time along axis 0).

    q_e, qd_e, qdd_e : ``(n, n_e)`` [m, m/s, m/s^2].
    tau : ``(n, 2)`` actuator torques (eq. 2.50) [N m].
    q_p : ``(n, 8)`` passive coordinates of the configuration the model was evaluated at
        (rigid motion for the linearised model, deformed mechanism for the nonlinear one).
    iterations : fixed-point iterations of the nonlinear model (0 for the linearised one).
    """

    q_e: np.ndarray
    qd_e: np.ndarray
    qdd_e: np.ndarray
    tau: np.ndarray
    q_p: np.ndarray
    iterations: int


def inverse_dynamics(
    mech: Mechanism, t, q_a, qd_a, qdd_a, q_p, *, tool_mass: float, gravity, q_e0, qd_e0=None,
    damping=None, nonlinear: bool = False, progress=None,
) -> IdmResult:
    """Elastic response and torques for prescribed actuated motion, eqs. (2.49)-(2.50).

    Parameters
    ----------
    mech:
        The mechanism.
    t ``(n,)`` [s]:
        Non-decreasing time grid; a repeated time is a zero-length step that switches to
        the right-hand limit of a discontinuous acceleration
        (:func:`~adeptsim.dynamics.integrators.newmark_ltv`).
    q_a, qd_a, qdd_a ``(n, 2)``:
        Prescribed actuated motion [rad, rad/s, rad/s^2] (rigid inverse kinematics).
    q_p ``(n, 8)``:
        Passive coordinates of the rigid motion (``q_e = 0``).
    tool_mass, gravity:
        Payload [kg] and gravitational acceleration ``(2,)`` [m/s^2].
    q_e0, qd_e0 ``(n_e,)``:
        Initial elastic state (``qd_e0`` default 0).
    damping:
        ``(n_e, n_e)`` damping matrix (:func:`modal_damping`) or ``None``.
    nonlinear:
        Full nonlinear terms (module docstring) instead of the linearised LTV model.
    progress:
        Optional callable ``progress(fraction)``.
    """
    from adeptsim.dynamics.integrators import newmark_ltv

    ta = np.asarray(t, dtype=float)
    n, ne = ta.shape[0], mech.n_e
    qa = _arr(q_a, N_A, "q_a", n)
    qda = _arr(qd_a, N_A, "qd_a", n)
    qdda = _arr(qdd_a, N_A, "qdd_a", n)
    qp = _arr(q_p, N_P, "q_p", n)
    K = np.asarray(mech.stiffness)
    C = None if damping is None or not np.any(damping) else np.asarray(damping, dtype=float)
    x0 = np.asarray(q_e0, dtype=float).reshape(ne)
    v0 = np.zeros(ne) if qd_e0 is None else np.asarray(qd_e0, dtype=float).reshape(ne)

    def report(x):
        if progress is not None:
            progress(float(min(max(x, 0.0), 1.0)))

    share = 0.3 if not nonlinear else 0.1
    red = _reduced_unique(mech, qa, qp, qda, tool_mass, gravity)
    report(share)
    M0 = red.M
    f0 = -(np.einsum("nij,nj->ni", M0[:, N_A:, :N_A], qdda) + red.H[:, N_A:])
    Mee = np.ascontiguousarray(M0[:, N_A:, N_A:])
    sol = newmark_ltv(ta, Mee, K, f0, x0, v0, C=C,
                      progress=None if progress is None else (lambda x: report(share + (1 - share) * x)))
    qe, qde, qdde = sol
    it = 0
    qp_out = qp
    if nonlinear:
        qp_d = qp
        scale = max(np.max(np.abs(qe)), 1e-300)
        for it in range(1, NONLINEAR_MAX_ITER + 1):
            qp_d = mm.solve_passive(mech, qa, qe, qp_d)
            rd = reduced_dynamics(mech, qa, qe, qp_d, qda, qde, tool_mass=tool_mass, gravity=gravity)
            R = (np.einsum("nij,nj->ni", rd.M[:, N_A:, N_A:] - Mee, qdde)
                 + np.einsum("nij,nj->ni", rd.M[:, N_A:, :N_A] - M0[:, N_A:, :N_A], qdda)
                 + rd.H[:, N_A:] - red.H[:, N_A:])
            new = newmark_ltv(ta, Mee, K, f0 - R, x0, v0, C=C)
            change = np.max(np.abs(new[0] - qe))
            qe, qde, qdde = new
            report(0.1 + 0.9 * it / NONLINEAR_MAX_ITER)
            if change <= NONLINEAR_TOL * scale:
                break
        qp_out = mm.solve_passive(mech, qa, qe, qp_d)
        rd = reduced_dynamics(mech, qa, qe, qp_out, qda, qde, tool_mass=tool_mass, gravity=gravity)
        Mf, Hf = rd.M, rd.H
    else:
        Mf, Hf = M0, red.H
    tau = (np.einsum("nij,nj->ni", Mf[:, :N_A, :N_A], qdda) + np.einsum("nij,nj->ni", Mf[:, :N_A, N_A:], qdde)
           + Hf[:, :N_A])
    report(1.0)
    return IdmResult(q_e=qe, qd_e=qde, qdd_e=qdde, tau=tau, q_p=qp_out, iterations=it)


# ----------------------------------------------------------------------------- elastic kinematics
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
    :func:`convective_closure`), both at the deformed configuration.

    Returns ``X, V, A`` ``(n, 2)`` [m, m/s, m/s^2] and the passive coordinates ``q_p (n, 8)``.
    """
    qa = _arr(q_a, N_A, "q_a")
    n = qa.shape[0]
    out_p = np.empty((n, N_P))
    V = np.empty((n, 2))
    Acc = np.empty((n, 2))
    for s in range(0, n, chunk):
        sl = slice(s, min(s + chunk, n))
        qp = mm.solve_passive(mech, qa[sl], q_e[sl], q_p_guess[sl], singular_tol=singular_tol)
        A, J = _jacobians(mech, qa[sl], q_e[sl], qp, singular_tol)
        qd_i = np.concatenate([qd_a[sl], qd_e[sl]], axis=1)
        qdd_i = np.concatenate([qdd_a[sl], qdd_e[sl]], axis=1)
        qd_p = np.einsum("npi,ni->np", J, qd_i)
        w = convective_closure(mech, qa[sl], q_e[sl], qp, qd_a[sl], qd_e[sl], qd_p)
        gamma = -np.linalg.solve(A, w[:, :, None])[:, :, 0]
        out_p[sl] = qp
        V[sl] = qd_p[:, 6:8]
        Acc[sl] = np.einsum("npi,ni->np", J[:, 6:8, :], qdd_i) + gamma[:, 6:8]
    return out_p[:, 6:8].copy(), V, Acc, out_p
