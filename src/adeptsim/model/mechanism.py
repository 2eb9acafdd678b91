"""The elastic five-bar assembled from its links (sections 2.1.6, 2.2.4 and 2.3.1 of the thesis).

Coordinates (eq. 2.36), fixed for the whole package
---------------------------------------------------
The generalized coordinate vector, after removing the implicitly constrained base positions
of the two proximal links, is ``q = (q_a, q_e, q_p)`` of size ``N = 2 + n_e + 8``:

``q_a`` (2)
    Actuated angles ``(q11, q21)`` [rad]: floating-frame angles of the left and right
    proximal links, absolute from +x (as :func:`adeptsim.kinematics.igm`).
``q_e`` (``n_e = 2 n1 + 2 n2``, 12 by default)
    Elastic amplitudes, leg by leg and link by link (the column order of eq. 2.94):
    ``(q_e11 [n1], q_e12 [n2], q_e21 [n1], q_e22 [n2])``, with ``n1 = robot.proximal.modes``
    bending modes (eq. 2.4) on each proximal link and ``n2 = robot.distal.modes`` axial modes
    (eq. 2.5) on each distal link [m], followed on each distal link by
    ``robot.distal.bending_modes`` pinned-pinned bending modes (0 in the thesis; see
    ``docs/distal_bending.md``).  :attr:`Mechanism.e_slices` gives the slices.
``q_p`` (8)
    Passive (dependent) coordinates ``(x12, y12, q12, x22, y22, q22, x, y)``: base position
    [m] and floating-frame angle [rad] of the left and right distal links, then the
    end-effector position [m] (the coordinates of the lumped tool mass).

Functions take ``q_a (n, 2)``, ``q_e (n, n_e)`` (or ``None`` for the undeformed robot) and
``q_p (n, 8)`` with configurations along axis 0, and return arrays with the same leading axis.

Assembly (eqs. 2.20-2.25)
-------------------------
Each link's local mass matrix (:meth:`LinkModel.mass_matrix`, base velocity in the floating
frame) is rotated into the global frame, ``M_R,j = R_j M_j R_j^T`` with
``R_j = blockdiag(R(theta_j), 1, I_k)`` (eq. 2.25 prints ``blockdiag(R, I_k)``; the ``1`` for
``theta_j`` is implied), and scattered into the rows/columns of its coordinates; the rows and
columns of the fixed proximal bases are dropped (section 2.1.6, last bullet).  A tool mass
``m_tool`` adds ``m_tool I_2`` on ``(x, y)``.  ``K`` is block diagonal over the elastic
coordinates (eqs. 2.21, 2.22).

Loop closure (eqs. 2.86-2.89, 2.92-2.95)
----------------------------------------
Eight constraint equations ``Psi(q) = 0`` in the row order of eq. 2.93::

    Psi_1 = X12 - (-a, 0) - R(q11) ((l1, 0) + Phi_11(1) q_e11)       (eq. 2.86)
    Psi_2 = X   - X12     - R(q12) ((l2, 0) + Phi_12(1) q_e12)       (eq. 2.87)
    Psi_3 = X22 - (+a, 0) - R(q21) ((l1, 0) + Phi_21(1) q_e21)       (eq. 2.88)
    Psi_4 = X   - X22     - R(q22) ((l2, 0) + Phi_22(1) q_e22)       (eq. 2.89)

and ``A = dPsi/dq_p``, ``B = dPsi/dq_e``, ``C = dPsi/dq_a``, so that
``A qd_p + B qd_e + C qd_a = 0`` (eq. 2.92).  The printed eqs. 2.93-2.95 are garbled (e.g. the
``q12`` column of A lacks ``l2``, signs of B differ between rows); the matrices here are the
exact derivatives of the equations above, checked against finite differences in the tests.
``J_e = -A^-1 B`` and ``J_a = -A^-1 C`` (notation after eq. 2.42, eq. 2.102).

``A`` is singular exactly when the two distal links are aligned (type II singularity):
eliminating ``X12``, ``X22`` and ``X`` leaves ``[v1, -v2]`` with ``v_i`` the ``q_i2`` columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from adeptsim import kinematics
from adeptsim.errors import InputError, ReachError
from adeptsim.model.links import DEFAULT_QUADRATURE, LinkModel, distal_model, proximal_model, rotation
from adeptsim.robot import Robot

__all__ = [
    "N_A",
    "check_singular",
    "N_P",
    "PASSIVE_NAMES",
    "LINK_NAMES",
    "Mechanism",
    "build_mechanism",
    "rigid_configuration",
    "inertia_matrix",
    "inertia_gradient",
    "stiffness_matrix",
    "gravity_forces",
    "closure_residual",
    "closure_jacobians",
    "dependent_jacobians",
    "solve_passive",
    "frequency_mass_matrix",
    "parallel_measure",
    "DEFAULT_SINGULAR_TOL",
]

N_A = 2
N_P = 8
PASSIVE_NAMES = ("x12", "y12", "q12", "x22", "y22", "q22", "x", "y")
LINK_NAMES = ("11", "12", "21", "22")

#: Default threshold on :func:`parallel_measure` below which ``A`` is treated as singular.
DEFAULT_SINGULAR_TOL = 1e-6

_DR = np.array([[0.0, -1.0], [1.0, 0.0]])  # R'(theta) = R(theta) _DR


@dataclass(frozen=True, eq=False)
class Mechanism:
    """Link models and coordinate layout of an elastic five-bar (see the module docstring).

    Build with :func:`build_mechanism`; treat as immutable.

    Attributes
    ----------
    robot:
        The :class:`~adeptsim.robot.Robot` it was built from.
    proximal, distal:
        The two :class:`~adeptsim.model.links.LinkModel` (left and right legs share them).
    n_e:
        Number of elastic coordinates.
    e_slices:
        ``{"11": slice, "12": ..., "21": ..., "22": ...}`` into ``q_e``.
    link_index:
        ``{name: (3 + k,) int array}``: position in the full ``q`` of each local coordinate
        ``(x_A, y_A, theta, q_e)`` of the link, ``-1`` for the fixed proximal bases.
    stiffness:
        ``K`` ``(n_e, n_e)`` [N/m], eqs. 2.21-2.22 restricted to ``q_e``.
    """

    robot: Robot
    proximal: LinkModel
    distal: LinkModel
    n_e: int
    e_slices: dict
    link_index: dict
    stiffness: np.ndarray

    @property
    def n_q(self) -> int:
        """Size ``N = 2 + n_e + 8`` of ``q = (q_a, q_e, q_p)``."""
        return N_A + self.n_e + N_P

    @property
    def a_slice(self) -> slice:
        return slice(0, N_A)

    @property
    def e_slice(self) -> slice:
        return slice(N_A, N_A + self.n_e)

    @property
    def p_slice(self) -> slice:
        return slice(N_A + self.n_e, self.n_q)

    @property
    def x_index(self) -> np.ndarray:
        """Positions of the end-effector coordinates ``(x, y)`` within ``q_p``."""
        return np.array([6, 7])

    def link(self, name: str) -> LinkModel:
        """The :class:`LinkModel` of link ``"11"``, ``"12"``, ``"21"`` or ``"22"``."""
        return self.proximal if name[1] == "1" else self.distal


@lru_cache(maxsize=32)
def _mechanism(robot: Robot, n_quad: int) -> Mechanism:
    prox = proximal_model(robot, n_quad=n_quad)
    dist = distal_model(robot, n_quad=n_quad)
    n1, n2 = prox.n_e, dist.n_e
    e_slices, start = {}, 0
    for name, k in zip(LINK_NAMES, (n1, n2, n1, n2)):
        e_slices[name] = slice(start, start + k)
        start += k
    n_e = start
    off = N_A + n_e
    frame = {"11": (-1, -1, 0), "12": (off, off + 1, off + 2), "21": (-1, -1, 1), "22": (off + 3, off + 4, off + 5)}
    link_index = {}
    for name in LINK_NAMES:
        s = e_slices[name]
        idx = np.array(list(frame[name]) + list(range(N_A + s.start, N_A + s.stop)))
        idx.setflags(write=False)
        link_index[name] = idx
    K = np.zeros((n_e, n_e))
    for name in LINK_NAMES:
        s = e_slices[name]
        K[s, s] = (prox if name[1] == "1" else dist).stiffness
    K.setflags(write=False)
    return Mechanism(robot, prox, dist, n_e, e_slices, link_index, K)


def build_mechanism(robot: Robot, *, n_quad: int = DEFAULT_QUADRATURE) -> Mechanism:
    """Build (cached per robot) the :class:`Mechanism` of ``robot``."""
    if not isinstance(robot, Robot):
        raise InputError("robot", f"expected an adeptsim.robot.Robot, got {type(robot).__name__}")
    return _mechanism(robot, int(n_quad))


# ----------------------------------------------------------------------------- inputs
def _batch(arr, width: int, name: str, n: int | None = None) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width:
        raise InputError(name, f"expected shape (n, {width}), got {np.shape(arr)}")
    if n is not None and a.shape[0] != n:
        raise InputError(name, f"expected {n} configurations, got {a.shape[0]}")
    return a


def _coords(mech: Mechanism, q_a, q_e, q_p):
    qa = _batch(q_a, N_A, "q_a")
    n = qa.shape[0]
    qp = _batch(q_p, N_P, "q_p", n)
    qe = np.zeros((n, mech.n_e)) if q_e is None else _batch(q_e, mech.n_e, "q_e", n)
    return qa, qe, qp


def _frame_angle(name: str, qa: np.ndarray, qp: np.ndarray) -> np.ndarray:
    return {"11": qa[:, 0], "12": qp[:, 2], "21": qa[:, 1], "22": qp[:, 5]}[name]


def rigid_configuration(robot: Robot, X) -> tuple[np.ndarray, np.ndarray]:
    """Undeformed configuration (``q_e = 0``) at end-effector points ``X`` ``(n, 2)`` [m].

    Uses :func:`adeptsim.kinematics.igm` (working mode of ``robot``); returns
    ``q_a (n, 2)`` [rad] and ``q_p (n, 8)`` with ``X12 = (-a, 0) + l1 u(q11)``,
    ``X22 = (a, 0) + l1 u(q21)`` (eqs. 2.86/2.88 with ``q_e = 0``).

    Raises :class:`ReachError` if a point is out of reach.
    """
    Xa = _batch(X, 2, "X")
    q = kinematics.igm(robot, Xa, unwrap=False)
    a, l1 = robot.base_offset, robot.proximal.length
    qa = q[:, [0, 2]]
    qp = np.column_stack([
        -a + l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0]), q[:, 1],
        a + l1 * np.cos(q[:, 2]), l1 * np.sin(q[:, 2]), q[:, 3],
        Xa[:, 0], Xa[:, 1],
    ])
    return qa, qp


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


def inertia_matrix(mech: Mechanism, q_a, q_e, q_p, tool_mass: float = 0.0) -> np.ndarray:
    """Global inertia matrix ``M(q)`` in the order ``(q_a, q_e, q_p)``, eqs. (2.20)-(2.25), (2.99).

    Returns ``(n, N, N)`` [kg, kg m, kg m^2].  ``q_e=None`` means the undeformed robot.
    ``tool_mass`` [kg] is a point mass on the end-effector coordinates ``(x, y)``.
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    tool_mass = _tool(tool_mass)
    n = qa.shape[0]
    M = np.zeros((n, mech.n_q, mech.n_q))
    for name in LINK_NAMES:
        link = mech.link(name)
        Mj = link.mass_matrix(qe[:, mech.e_slices[name]])
        Mj = _rotate(Mj, rotation(_frame_angle(name, qa, qp)))
        _scatter(M, Mj, mech.link_index[name])
    p = mech.p_slice.start
    M[:, p + 6, p + 6] += tool_mass
    M[:, p + 7, p + 7] += tool_mass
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


def gravity_forces(mech: Mechanism, q_a, q_e, q_p, gravity, tool_mass: float = 0.0) -> np.ndarray:
    """Generalized gravity forces ``Q_g = -dV_g/dq``, shape ``(n, N)`` (eqs. 2.30-2.33).

    ``V_g = -sum_j m_j g.(r_A,j + R(theta_j) c_j(q_e)) - m_tool g.X`` with ``c_j`` the first
    moment of :meth:`LinkModel.first_moment` and ``g`` the gravitational acceleration vector
    ``gravity`` (2,) [m/s^2] (the thesis's case default is ``(0, +9.81)``, see docs/thesis_account.md).
    Eq. 2.32 prints the special case ``g = (0, -g)`` for the rigid part only.
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    tool_mass = _tool(tool_mass)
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
    Q[:, p + 6] += tool_mass * gv[0]
    Q[:, p + 7] += tool_mass * gv[1]
    return Q


def _tool(tool_mass) -> float:
    m = float(tool_mass)
    if not m >= 0.0:
        raise InputError("tool_mass", f"must be >= 0 kg, got {tool_mass!r}")
    return m


# ----------------------------------------------------------------------------- closure
def _legs(mech: Mechanism, qa, qe, qp):
    """Per-leg data: (base, proximal angle, proximal tip vector, distal angle, distal tip vector)."""
    r = mech.robot
    l1, l2 = r.proximal.length, r.distal.length
    out = []
    for leg, (prox, dist, b) in enumerate((("11", "12", -r.base_offset), ("21", "22", r.base_offset))):
        u1 = mech.proximal.tip_displacement(qe[:, mech.e_slices[prox]])
        u2 = mech.distal.tip_displacement(qe[:, mech.e_slices[dist]])
        u1[:, 0] += l1
        u2[:, 0] += l2
        out.append((b, qa[:, leg], u1, qp[:, 2 + 3 * leg], u2))
    return out


def closure_residual(mech: Mechanism, q_a, q_e, q_p) -> np.ndarray:
    """``Psi(q)`` of eqs. (2.86)-(2.89), shape ``(n, 8)`` [m], row order of eq. 2.93."""
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    X = qp[:, 6:8]
    res = np.empty((qa.shape[0], 8))
    for leg, (b, th1, v1, th2, v2) in enumerate(_legs(mech, qa, qe, qp)):
        Xe = qp[:, 3 * leg: 3 * leg + 2]
        base = np.array([b, 0.0])
        res[:, 4 * leg: 4 * leg + 2] = Xe - base - np.einsum("nij,nj->ni", rotation(th1), v1)
        res[:, 4 * leg + 2: 4 * leg + 4] = X - Xe - np.einsum("nij,nj->ni", rotation(th2), v2)
    return res


def closure_jacobians(mech: Mechanism, q_a, q_e, q_p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A (n, 8, 8)``, ``B (n, 8, n_e)``, ``C (n, 8, 2)`` of eq. (2.92): derivatives of ``Psi``.

    ``A = dPsi/dq_p``, ``B = dPsi/dq_e``, ``C = dPsi/dq_a`` (eqs. 2.93-2.95, re-derived; see
    the module docstring).
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    n = qa.shape[0]
    A = np.zeros((n, 8, 8))
    B = np.zeros((n, 8, mech.n_e))
    C = np.zeros((n, 8, 2))
    I2 = np.eye(2)
    for leg, (b, th1, v1, th2, v2) in enumerate(_legs(mech, qa, qe, qp)):
        r0 = 4 * leg  # rows of Psi_1 / Psi_3
        r1 = r0 + 2   # rows of Psi_2 / Psi_4
        pe = 3 * leg  # columns of (x_i2, y_i2, q_i2)
        R1, R2 = rotation(th1), rotation(th2)
        A[:, r0:r0 + 2, pe:pe + 2] = I2
        A[:, r1:r1 + 2, pe:pe + 2] = -I2
        A[:, r1:r1 + 2, pe + 2] = -np.einsum("nij,jk,nk->ni", R2, _DR, v2)
        A[:, r1:r1 + 2, 6:8] = I2
        C[:, r0:r0 + 2, leg] = -np.einsum("nij,jk,nk->ni", R1, _DR, v1)
        prox, dist = ("11", "12") if leg == 0 else ("21", "22")
        B[:, r0:r0 + 2, mech.e_slices[prox]] = -R1 @ mech.proximal.tip
        B[:, r1:r1 + 2, mech.e_slices[dist]] = -R2 @ mech.distal.tip
    return A, B, C


def parallel_measure(A: np.ndarray) -> np.ndarray:
    """Type II figure ``|v1 x v2| / (|v1| |v2|)`` of closure matrices ``A`` ``(n, 8, 8)``, in [0, 1].

    ``v_i`` is the ``q_i2`` column of ``A`` in the ``Psi_2``/``Psi_4`` rows (the deformed
    distal link vector turned by 90 degrees); ``det A = -(v1 x v2)``.  0 means the distal
    links are aligned and ``A`` is singular.
    """
    v1 = A[:, 2:4, 2]
    v2 = A[:, 6:8, 5]
    cross = v1[:, 0] * v2[:, 1] - v1[:, 1] * v2[:, 0]
    return np.abs(cross) / (np.linalg.norm(v1, axis=1) * np.linalg.norm(v2, axis=1))


def check_singular(A: np.ndarray, tol: float, qp: np.ndarray) -> None:
    s = parallel_measure(A)
    bad = ~(s >= tol)
    if bad.any():
        k = int(np.argmax(bad))
        raise ReachError(
            f"configuration {k}, X = ({qp[k, 6]:.4f}, {qp[k, 7]:.4f}) m: parallel (type II) "
            f"singularity, the distal links are aligned (|sin(q12 - q22)| = {s[k]:.3g} < {tol:.3g}); "
            "the loop-closure matrix A of eq. 2.93 is singular"
        )


def dependent_jacobians(
    mech: Mechanism, q_a, q_e, q_p, *, singular_tol: float = DEFAULT_SINGULAR_TOL
) -> tuple[np.ndarray, np.ndarray]:
    """``J_a = -A^-1 C`` ``(n, 8, 2)`` and ``J_e = -A^-1 B`` ``(n, 8, n_e)`` (after eq. 2.42; eq. 2.102).

    ``qd_p = J_a qd_a + J_e qd_e`` (eq. 2.96).  Raises :class:`ReachError` at a type II
    singularity (:func:`parallel_measure` below ``singular_tol``).
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p)
    A, B, C = closure_jacobians(mech, qa, qe, qp)
    check_singular(A, singular_tol, qp)
    J = -np.linalg.solve(A, np.concatenate([C, B], axis=2))
    return J[:, :, :N_A], J[:, :, N_A:]


def solve_passive(
    mech: Mechanism, q_a, q_e, q_p0, *, tol: float = 1e-13, max_iter: int = 30,
    singular_tol: float = DEFAULT_SINGULAR_TOL,
) -> np.ndarray:
    """Passive coordinates closing the loops for given ``q_a``, ``q_e`` (elastic IGM, section 2.2.2).

    Newton iteration on ``Psi(q_a, q_e, q_p) = 0`` (eqs. 2.86-2.89) with the Jacobian ``A``,
    started from ``q_p0`` ``(n, 8)`` (e.g. the previous time step or
    :func:`rigid_configuration`).  This replaces the closed-form eqs. 2.67-2.79, whose printed
    forms are garbled (eqs. 2.72 and 2.77 disagree), and picks the assembly mode nearest
    ``q_p0``.  ``tol`` is on the residual [m].  Raises :class:`ReachError` if it does not converge.
    """
    qa, qe, qp = _coords(mech, q_a, q_e, q_p0)
    qp = qp.copy()
    for _ in range(max_iter):
        res = closure_residual(mech, qa, qe, qp)
        err = np.max(np.abs(res), axis=1)
        if np.all(err <= tol):
            return qp
        A, _, _ = closure_jacobians(mech, qa, qe, qp)
        check_singular(A, singular_tol, qp)
        qp -= np.linalg.solve(A, res[:, :, None])[:, :, 0]
    k = int(np.argmax(err))
    raise ReachError(
        f"configuration {k}: loop closure did not converge in {max_iter} Newton steps "
        f"(residual {err[k]:.3g} m); the elastic deformation is too large or q_p0 too far"
    )


# ----------------------------------------------------------------------------- modal mass
def frequency_mass_matrix(
    mech: Mechanism, q_a, q_e, q_p, tool_mass: float = 0.0, *,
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
    tool_mass = _tool(tool_mass)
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
    if tool_mass:
        Jx = J_e[:, 6:8, :]
        Mf += tool_mass * np.einsum("nai,naj->nij", Jx, Jx)
    return 0.5 * (Mf + np.swapaxes(Mf, 1, 2))
