"""The elastic five-bar as a mechanism of four links (sections 2.1.6, 2.2.4 and 2.3.1 of the
thesis): its coordinates, its link models and its loop closure.  The mass, stiffness and gravity
terms assembled from the links are :mod:`adeptsim.model.assembly`.

Coordinates (eq. 2.36), fixed for the whole package
---------------------------------------------------
The generalized coordinate vector, after removing the implicitly constrained base positions
of the two proximal links, is ``q = (q_a, q_e, q_p)`` of size ``N = 2 + n_e + 8``:

``q_a`` (2)
    Actuated angles ``(q11, q21)`` [rad]: floating-frame angles of the left and right
    proximal links, absolute from +x (as :func:`adeptsim.kinematics.igm`).
``q_e`` (``n_e = 2 n1 + 2 n2``, 12 by default)
    Elastic amplitudes, leg by leg and link by link (the column order of eq. 2.94):
    ``(q_e11 [n1], q_e12 [n2], q_e21 [n1], q_e22 [n2])``, with ``n1 = robot.proximal.n_modes``
    bending modes (eq. 2.4) on each proximal link and ``n2 = robot.distal.n_modes`` axial modes
    (eq. 2.5) on each distal link [m], followed on each distal link by
    ``robot.distal.n_bending_modes`` pinned-pinned bending modes (0 in the thesis; see
    ``docs/distal_bending.md``).  :attr:`Mechanism.e_slices` gives the slices.
``q_p`` (8)
    Passive (dependent) coordinates ``(x12, y12, q12, x22, y22, q22, x, y)``: base position
    [m] and floating-frame angle [rad] of the left and right distal links, then the
    end-effector position [m] (the coordinates of the lumped tool mass).

Functions take ``q_a (n, 2)``, ``q_e (n, n_e)`` (or ``None`` for the undeformed robot) and
``q_p (n, 8)`` with configurations along axis 0, and return arrays with the same leading axis.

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
    "closure_residual",
    "closure_jacobians",
    "dependent_jacobians",
    "solve_passive",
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


def _tool(payload) -> float:
    m = float(payload)
    if not m >= 0.0:
        raise InputError("payload", f"must be >= 0 kg, got {payload!r}")
    return m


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
