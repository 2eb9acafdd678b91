"""Rigid geometric and kinematic model of the planar five-bar (section 2.2 of the thesis).

Conventions (fixed for the whole package)
-----------------------------------------
* End-effector points ``X`` are ``(n, 2)`` arrays ``[x, y]`` [m]; a single point may be
  given as ``(2,)`` and then every result loses its leading axis as well.
* Joint coordinates are ``(n, 4)`` arrays ``q = [q11, q12, q21, q22]`` [rad]: absolute angles,
  measured from +x, of the proximal-left, distal-left, proximal-right and distal-right links
  (eqs. 2.58/2.59)::

      X = (-a, 0) + l1 (cos q11, sin q11) + l2 (cos q12, sin q12)      (left leg,  i = 1)
      X = (+a, 0) + l1 (cos q21, sin q21) + l2 (cos q22, sin q22)      (right leg, i = 2)

  The actuated coordinates are ``q_a = q[:, [0, 2]]``.
* Time runs along axis 0.  Along a trajectory the angles are unwrapped (``np.unwrap`` along
  axis 0), so they are continuous in time and may leave (-pi, pi]; the first sample is always
  the principal value in (-pi, pi].

Working mode
------------
Eqs. 2.61/2.63 are used in the form checked in ``docs/thesis_account.md``::

    q_i1 = 2 atan((-B + eps_i sqrt(A^2 + B^2 - C^2)) / (C - A)),
    A = -2 l1 (x - b),  B = -2 l1 y,  C = (x - b)^2 + y^2 + l1^2 - l2^2,

with ``b = -a`` (left) and ``b = +a`` (right); the printed eq. 2.60 drops the ``y`` of the
``B sin q`` term, restored here.  ``eps = robot.working_mode``, default ``(+1, -1)``.  The
formula follows from ``A cos q + B sin q + C = 0`` with ``t = tan(q/2)``:
``(C - A) t^2 + 2 B t + (C + A) = 0``.  It is evaluated with ``arctan2`` (and the conjugate
form ``t = (C + A) / (-B - eps sqrt(...))`` where that is better conditioned), so ``C = A``
is no division by zero.  With this formula ``eps`` selects the sign of
``sin(q_i2 - q_i1)``: ``sign(sin(q_i2 - q_i1)) = -eps_i`` everywhere in the workspace
(checked by the tests), i.e. the default ``(+1, -1)`` is the "elbows out" mode.

Printed-equation errata handled here (see the docstrings): eq. 2.60 (missing ``y``),
eq. 2.64 (``y - (-l1 sin q11)`` must read ``y - l1 sin q11``), eq. 2.85 (``qdot_L2`` must
read ``qdot_Li``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adeptsim.errors import InputError, ReachError
from adeptsim.robot import Robot

__all__ = [
    "igm",
    "dgm",
    "joint_rates",
    "joint_accels",
    "joint_motion",
    "joint_trajectory",
    "singularity_measures",
    "check_reachable",
    "workspace_map",
    "DEFAULT_MARGIN",
]

#: Default margin on the singularity measures of :func:`check_reachable` (|sin| of the
#: angle between the links, i.e. about 2.9 degrees from a singular configuration).
DEFAULT_MARGIN = 0.05

_LEG_NAMES = ("left", "right")


# ----------------------------------------------------------------------------- helpers
def _as_points(X: Any, name: str = "X") -> tuple[np.ndarray, bool]:
    """Return ``(X as (n, 2) float array, was_single_point)``."""
    arr = np.asarray(X, dtype=float)
    if arr.ndim == 1 and arr.shape == (2,):
        arr, single = arr[None, :], True
    elif arr.ndim == 2 and arr.shape[1] == 2:
        single = False
    else:
        raise InputError(name, f"expected shape (n, 2) or (2,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        k = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise InputError(name, f"sample {k} is not finite: {arr[k].tolist()}")
    return arr, single


def _as_joints(q: Any, name: str = "q") -> tuple[np.ndarray, bool]:
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 1 and arr.shape == (4,):
        return arr[None, :], True
    if arr.ndim == 2 and arr.shape[1] == 4:
        return arr, False
    raise InputError(name, f"expected shape (n, 4) or (4,), got {arr.shape}")


def _out(arr: np.ndarray, single: bool) -> np.ndarray:
    return arr[0] if single else arr


def _eps(robot: Robot) -> tuple[int, int]:
    eps = tuple(int(e) for e in robot.working_mode)
    if len(eps) != 2 or any(e not in (-1, 1) for e in eps):
        raise InputError("robot.working_mode", f"must be two signs (+1 or -1), got {robot.working_mode}")
    return eps  # type: ignore[return-value]


def _bases(robot: Robot) -> tuple[float, float]:
    a = float(robot.base_offset)
    return -a, a


def _leg_discriminant(robot: Robot, X: np.ndarray, b: float) -> tuple[np.ndarray, ...]:
    """A, B, C and D = A^2 + B^2 - C^2 of eq. 2.60 (y restored) for a leg with base (b, 0)."""
    l1, l2 = robot.proximal.length, robot.distal.length
    dx = X[:, 0] - b
    y = X[:, 1]
    A = -2.0 * l1 * dx
    B = -2.0 * l1 * y
    C = dx**2 + y**2 + l1**2 - l2**2
    D = A**2 + B**2 - C**2
    return A, B, C, D


def _leg_igm(robot: Robot, X: np.ndarray, b: float, eps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Proximal and distal angles of one leg (eqs. 2.61/2.63 and 2.64/2.65), principal values.

    Returns ``(q_proximal, q_distal, D)``; angles are nan where ``D < 0`` (unreachable).
    """
    l1 = robot.proximal.length
    A, B, C, D = _leg_discriminant(robot, X, b)
    s = np.sqrt(np.where(D >= 0.0, D, np.nan))
    # t = tan(q/2) = n1/d1 = n2/d2 (the second is the conjugate form of the same root).
    n1, d1 = -B + eps * s, C - A
    n2, d2 = C + A, -B - eps * s
    use1 = n1 * n1 + d1 * d1 >= n2 * n2 + d2 * d2     # the better-conditioned form
    q1 = 2.0 * np.arctan2(np.where(use1, n1, n2), np.where(use1, d1, d2))   # in [-2 pi, 2 pi]
    q1 = np.where(q1 > np.pi, q1 - 2.0 * np.pi, np.where(q1 <= -np.pi, q1 + 2.0 * np.pi, q1))  # (-pi, pi]
    # eq. 2.64 / 2.65 (2.64 prints y - (-l1 sin q11); the minus inside is a typo)
    q2 = np.arctan2(X[:, 1] - l1 * np.sin(q1), X[:, 0] - b - l1 * np.cos(q1))
    return q1, q2, D


def _igm_unchecked(robot: Robot, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (n, 4), principal values, nan where unreachable; and D (n, 2)."""
    eps = _eps(robot)
    q = np.empty((X.shape[0], 4))
    D = np.empty((X.shape[0], 2))
    for i, (b, e) in enumerate(zip(_bases(robot), eps)):
        q[:, 2 * i], q[:, 2 * i + 1], D[:, i] = _leg_igm(robot, X, b, e)
    return q, D


def _unreachable_reason(robot: Robot, X: np.ndarray, k: int, leg: int) -> str:
    b = _bases(robot)[leg]
    l1, l2 = robot.proximal.length, robot.distal.length
    r = float(np.hypot(X[k, 0] - b, X[k, 1]))
    if r > l1 + l2:
        detail = f"|X - base| = {r:.4f} m > l1 + l2 = {l1 + l2:.4f} m"
    else:
        detail = f"|X - base| = {r:.4f} m < |l1 - l2| = {abs(l1 - l2):.4f} m"
    return f"outside the workspace of the {_LEG_NAMES[leg]} leg ({detail})"


# ----------------------------------------------------------------------------- geometry
def igm(robot: Robot, X: Any, *, unwrap: bool = True) -> np.ndarray:
    """Rigid inverse geometric model, eqs. (2.58)-(2.65) of the thesis.

    Parameters
    ----------
    robot:
        Geometry and working mode ``(eps_left, eps_right)``.
    X:
        End-effector positions, ``(n, 2)`` or ``(2,)`` [m].
    unwrap:
        For ``(n, 2)`` input, unwrap the angles along axis 0 (time) so that a trajectory has
        continuous angles (no 2 pi jumps).  The first sample is the principal value.

    Returns
    -------
    q : ``(n, 4)`` or ``(4,)`` [rad], ``[q11, q12, q21, q22]``.

    Raises
    ------
    ReachError
        If any point is out of reach of a leg (``A^2 + B^2 < C^2`` in eq. 2.61/2.63); the
        message names the first such index and position.

    Notes
    -----
    Eq. 2.60 as printed loses the ``y`` in ``B sin q11``; eq. 2.64 prints
    ``sin q12 = (y - (-l1 sin q11)) / l2``.  Both are typos: the forms used here follow
    directly from eqs. 2.58/2.59 (see the module docstring for the derivation).
    """
    Xa, single = _as_points(X)
    q, D = _igm_unchecked(robot, Xa)
    bad = ~(D >= 0.0)
    if bad.any():
        k, leg = np.argwhere(bad)[0]
        raise ReachError(
            f"sample {k}, X = ({Xa[k, 0]:.4f}, {Xa[k, 1]:.4f}) m: "
            + _unreachable_reason(robot, Xa, int(k), int(leg))
        )
    if unwrap and not single and q.shape[0] > 1:
        q = np.unwrap(q, axis=0)
    return _out(q, single)


def dgm(robot: Robot, q11: Any, q21: Any, *, assembly: int | None = None) -> np.ndarray:
    """Rigid direct geometric model of the five-bar (closed form, from eqs. 2.58/2.59).

    The elbows ``E1 = (-a, 0) + l1 u(q11)`` and ``E2 = (a, 0) + l1 u(q21)`` are known; ``X``
    is an intersection of the two circles of radius ``l2`` about them::

        X = (E1 + E2)/2 + sigma h n,  h = sqrt(l2^2 - |E2 - E1|^2 / 4),
        n = rot90(E2 - E1) / |E2 - E1|.

    ``sigma = +1`` gives ``sin(q22 - q12) > 0``: the end effector on the far side of the
    elbow line from the base, the assembly mode of the thesis's workspace.

    Parameters
    ----------
    q11, q21:
        Actuated angles [rad], scalars or ``(n,)`` arrays.
    assembly:
        ``+1`` or ``-1`` forces ``sign(sin(q22 - q12))``.  ``None`` (default) chooses, sample
        by sample, the intersection whose leg configurations match ``robot.working_mode``
        (``sign(sin(q_i2 - q_i1)) = -eps_i``); where both or neither match it takes ``+1``.
        Hence ``dgm(robot, *igm(robot, X)[..., [0, 2]].T) == X`` wherever the assembly mode
        of ``X`` is determined by the working mode, and always when ``assembly`` is passed.

    Returns
    -------
    X : ``(n, 2)`` or ``(2,)`` [m]; nan where the elbows coincide (a type II singularity of
    the elbows-in modes, where ``X`` is undetermined).

    Raises
    ------
    ReachError
        If the elbows are more than ``2 l2`` apart (the distal links cannot close the loop).
    """
    q11a = np.asarray(q11, dtype=float)
    q21a = np.asarray(q21, dtype=float)
    single = q11a.ndim == 0 and q21a.ndim == 0
    q11a, q21a = np.broadcast_arrays(np.atleast_1d(q11a), np.atleast_1d(q21a))
    if q11a.ndim != 1:
        raise InputError("q", f"q11 and q21 must be scalars or 1-D arrays, got shape {q11a.shape}")
    if assembly not in (None, 1, -1):
        raise InputError("assembly", f"must be +1, -1 or None, got {assembly!r}")
    l1, l2 = robot.proximal.length, robot.distal.length
    bl, br = _bases(robot)
    E1 = np.stack([bl + l1 * np.cos(q11a), l1 * np.sin(q11a)], axis=-1)
    E2 = np.stack([br + l1 * np.cos(q21a), l1 * np.sin(q21a)], axis=-1)
    d = E2 - E1
    dist2 = np.sum(d**2, axis=-1)
    h2 = l2**2 - dist2 / 4.0
    if np.any(~(h2 >= 0.0)):
        k = int(np.argwhere(~(h2 >= 0.0))[0, 0])
        raise ReachError(
            f"sample {k}, q11 = {q11a[k]:.4f} rad, q21 = {q21a[k]:.4f} rad: elbows "
            f"{np.sqrt(dist2[k]):.4f} m apart > 2 l2 = {2 * l2:.4f} m, the loop cannot close"
        )
    h = np.sqrt(h2)
    dist = np.sqrt(dist2)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.stack([-d[:, 1], d[:, 0]], axis=-1) / dist[:, None]
    M = 0.5 * (E1 + E2)
    Xp = M + h[:, None] * n  # sigma = +1
    Xm = M - h[:, None] * n
    if assembly is not None:
        X = Xp if assembly == 1 else Xm
    else:
        eps = _eps(robot)

        def matches(Xc: np.ndarray) -> np.ndarray:
            ok = np.ones(Xc.shape[0], dtype=bool)
            for E, qa, e in ((E1, q11a, eps[0]), (E2, q21a, eps[1])):
                v = Xc - E  # l2 u(q_i2)
                cross = np.cos(qa) * v[:, 1] - np.sin(qa) * v[:, 0]  # l2 sin(q_i2 - q_i1)
                ok &= np.sign(cross) == -e
            return ok

        mp, mm = matches(Xp), matches(Xm)
        X = np.where((mm & ~mp)[:, None], Xm, Xp)
    return X[0] if single else X


# ----------------------------------------------------------------------------- kinematics
def _leg_terms(robot: Robot, q: np.ndarray) -> tuple[tuple, tuple]:
    """``(l1, l2, cos q_i1, sin q_i1, cos q_i2, sin q_i2, sin(q_i2 - q_i1))`` of both legs, the
    trigonometry of ``q (n, 4)`` evaluated once for both legs."""
    l1, l2 = robot.proximal.length, robot.distal.length
    c, s = np.cos(q), np.sin(q)
    s21 = np.sin(q[:, [1, 3]] - q[:, [0, 2]])  # det B_Li = l1 l2 sin(q_i2 - q_i1)
    return tuple((l1, l2, c[:, 2 * i], s[:, 2 * i], c[:, 2 * i + 1], s[:, 2 * i + 1], s21[:, i]) for i in (0, 1))


def _solve_leg(l1, l2, c1, s1, c2, s2, s21, v):
    """Solve B_Li w = v (eq. 2.81) in closed form; B_Li^-1 = adj(B_Li) / (l1 l2 sin(q_i2 - q_i1))."""
    with np.errstate(divide="ignore", invalid="ignore"):
        w1 = (c2 * v[:, 0] + s2 * v[:, 1]) / (l1 * s21)
        w2 = -(c1 * v[:, 0] + s1 * v[:, 1]) / (l2 * s21)
    return w1, w2


def joint_rates(robot: Robot, q: Any, Xd: Any) -> np.ndarray:
    """Joint rates of both legs from the end-effector velocity, eqs. (2.80)-(2.83).

    Differentiating the loop closure of leg i (eq. 2.58/2.59) gives
    ``Xd = B_Li [qd_i1, qd_i2]`` with ``B_Li = [[-l1 sin q_i1, -l2 sin q_i2],
    [l1 cos q_i1, l2 cos q_i2]]`` (eq. 2.81) and ``det B_Li = l1 l2 sin(q_i2 - q_i1)``, so
    (closed-form inverse)::

        qd_i1 =  (cos q_i2 xd + sin q_i2 yd) / (l1 sin(q_i2 - q_i1))
        qd_i2 = -(cos q_i1 xd + sin q_i1 yd) / (l2 sin(q_i2 - q_i1))

    Parameters: ``q`` ``(n, 4)`` [rad] (from :func:`igm`), ``Xd`` ``(n, 2)`` [m/s].
    Returns ``qd`` ``(n, 4)`` [rad/s] (``(4,)`` for single-sample input).  Infinite at a
    serial (type I) singularity.
    """
    qa, single = _as_joints(q)
    Xda, single_x = _as_points(Xd, "Xd")
    if Xda.shape[0] != qa.shape[0]:
        raise InputError("Xd", f"{Xda.shape[0]} samples for {qa.shape[0]} joint samples")
    return _out(_rates(_leg_terms(robot, qa), Xda), single and single_x)


def _rates(terms, Xd: np.ndarray) -> np.ndarray:
    qd = np.empty((Xd.shape[0], 4))
    for leg in (0, 1):
        qd[:, 2 * leg], qd[:, 2 * leg + 1] = _solve_leg(*terms[leg], Xd)
    return qd


def _accels(terms, qd: np.ndarray, Xdd: np.ndarray) -> np.ndarray:
    qdd = np.empty((Xdd.shape[0], 4))
    for leg in (0, 1):
        l1, l2, c1, s1, c2, s2, s21 = terms[leg]
        w1, w2 = qd[:, 2 * leg], qd[:, 2 * leg + 1]
        rhs = np.empty_like(Xdd)
        rhs[:, 0] = Xdd[:, 0] + l1 * w1**2 * c1 + l2 * w2**2 * c2
        rhs[:, 1] = Xdd[:, 1] + l1 * w1**2 * s1 + l2 * w2**2 * s2
        qdd[:, 2 * leg], qdd[:, 2 * leg + 1] = _solve_leg(l1, l2, c1, s1, c2, s2, s21, rhs)
    return qdd


def joint_motion(robot: Robot, q: Any, Xd: Any, Xdd: Any) -> tuple[np.ndarray, np.ndarray]:
    """:func:`joint_rates` and :func:`joint_accels` in one call (eqs. 2.80-2.85), the leg
    trigonometry evaluated once.  ``q`` ``(n, 4)``, ``Xd``, ``Xdd`` ``(n, 2)``; returns
    ``(qd, qdd)``, each ``(n, 4)``."""
    qa, _ = _as_joints(q)
    Xda, _ = _as_points(Xd, "Xd")
    Xdda, _ = _as_points(Xdd, "Xdd")
    if not (qa.shape[0] == Xda.shape[0] == Xdda.shape[0]):
        raise InputError("Xdd", "q, Xd and Xdd must have the same number of samples")
    terms = _leg_terms(robot, qa)
    qd = _rates(terms, Xda)
    return qd, _accels(terms, qd, Xdda)


def joint_accels(robot: Robot, q: Any, qd: Any, Xdd: Any) -> np.ndarray:
    """Joint accelerations of both legs, eqs. (2.84)-(2.85).

    Differentiating eq. 2.81 once more: ``Xdd = B_Li qdd_Li + Bdot_Li qd_Li`` with
    ``Bdot_Li qd_Li = -l1 qd_i1^2 u(q_i1) - l2 qd_i2^2 u(q_i2)``, ``u(q) = (cos q, sin q)``, so

        ``qdd_Li = B_Li^-1 (Xdd + l1 qd_i1^2 u(q_i1) + l2 qd_i2^2 u(q_i2))``.

    (Eq. 2.85 prints ``qdot_L2`` in the leg-i formula; it is ``qdot_Li``.)

    Parameters: ``q`` ``(n, 4)`` [rad], ``qd`` ``(n, 4)`` [rad/s] (from :func:`joint_rates`),
    ``Xdd`` ``(n, 2)`` [m/s^2].  Returns ``qdd`` ``(n, 4)`` [rad/s^2].
    """
    qa, single = _as_joints(q)
    qda, _ = _as_joints(qd, "qd")
    Xdda, single_x = _as_points(Xdd, "Xdd")
    if not (qa.shape[0] == qda.shape[0] == Xdda.shape[0]):
        raise InputError("Xdd", "q, qd and Xdd must have the same number of samples")
    return _out(_accels(_leg_terms(robot, qa), qda, Xdda), single and single_x)


def joint_trajectory(robot: Robot, traj: Any) -> dict[str, np.ndarray]:
    """Rigid joint-space trajectory of a sampled task-space trajectory (section 3.3).

    ``traj`` is any object with ``position``, ``velocity`` and ``acceleration`` ``(n, 2)``
    arrays ([m], [m/s], [m/s^2]), e.g. the result of ``adeptsim.trajectory.sample_trajectory``.
    Returns ``dict(q, qd, qdd)``, each ``(n, 4)`` (eqs. 2.58-2.65, 2.80-2.85); ``q`` is
    unwrapped along time.  Raises :class:`ReachError` if a sample is out of reach.
    """
    q = igm(robot, np.asarray(traj.position, dtype=float), unwrap=True)
    qd, qdd = joint_motion(robot, q, traj.velocity, traj.acceleration)
    return {"q": q, "qd": qd, "qdd": qdd}


# ----------------------------------------------------------------------------- singularities
def _parallel_jacobian_cond(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Inverse condition number of the rigid Jacobian J = dX/dq_a, in [0, 1].

    Projecting each loop closure on its distal direction ``u_i2`` removes the passive rate:
    ``A Xd = Bq q_a_dot`` with ``A = [u12^T; u22^T]`` (``det A = sin(q22 - q12)``, type II)
    and ``Bq = diag(l1 sin(q12 - q11), l1 sin(q22 - q21))`` (type I); ``J = A^-1 Bq``.
    ``M = adj(A) Bq = det(A) J`` has the same condition number and stays finite at both
    kinds of singularity, where it drops rank and the figure goes to 0.
    For a 2x2 matrix ``sigma_min / sigma_max = 2 |det M| / (|M|_F^2 + sqrt(|M|_F^4 - 4 det^2))``.
    """
    l1 = robot.proximal.length
    c12, s12, c22, s22 = np.cos(q[:, 1]), np.sin(q[:, 1]), np.cos(q[:, 3]), np.sin(q[:, 3])
    b1 = l1 * np.sin(q[:, 1] - q[:, 0])
    b2 = l1 * np.sin(q[:, 3] - q[:, 2])
    # adj(A) = [[s22, -s12], [-c22, c12]] for A = [[c12, s12], [c22, s22]]; M = adj(A) diag(b1, b2)
    m11, m12, m21, m22 = s22 * b1, -s12 * b2, -c22 * b1, c12 * b2
    det = np.abs(m11 * m22 - m12 * m21)
    fro2 = m11**2 + m12**2 + m21**2 + m22**2
    root = np.sqrt(np.maximum(fro2**2 - 4.0 * det**2, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(fro2 > 0.0, 2.0 * det / (fro2 + root), 0.0)
    return np.clip(ratio, 0.0, 1.0)


def singularity_measures(robot: Robot, q: Any, *, transmission: bool = True) -> dict[str, np.ndarray]:
    """Distance-to-singularity figures of a configuration (section 2.3.2 discusses both types).

    Returns a dict of arrays (leading axis dropped for a single ``(4,)`` input):

    ``serial`` ``(n, 2)``
        Type I (serial) figure of each leg, ``|sin(q_i2 - q_i1)|`` = ``|det B_Li| / (l1 l2)``
        (eq. 2.81): 0 when a leg is fully stretched or folded (workspace boundary).
    ``parallel`` ``(n,)``
        Type II (parallel) figure ``|sin(q12 - q22)|``, the determinant of the matrix of
        distal directions (0 when the two distal links are aligned, the end effector gains
        an uncontrolled degree of freedom).
    ``transmission`` ``(n,)``
        Inverse condition number ``sigma_min / sigma_max`` in [0, 1] of the rigid Jacobian
        ``J = dX/dq_a`` (see :func:`_parallel_jacobian_cond`); 1 is isotropic velocity
        transmission, 0 either singularity.  Dimensionally sound: both columns are [m/rad].
        Left out with ``transmission=False``.
    """
    qa, single = _as_joints(q)
    serial = np.abs(np.sin(qa[:, [1, 3]] - qa[:, [0, 2]]))
    parallel = np.abs(np.sin(qa[:, 1] - qa[:, 3]))
    out = {"serial": serial, "parallel": parallel}
    if transmission:
        out["transmission"] = _parallel_jacobian_cond(robot, qa)
    if single:
        out = {k: v[0] for k, v in out.items()}
    return out


def check_reachable(
    robot: Robot,
    t: Any,
    X: Any,
    margin: float = DEFAULT_MARGIN,
    *,
    parallel_margin: float | None = None,
    transmission: bool = True,
) -> dict[str, np.ndarray]:
    """Check that a sampled trajectory stays in the workspace and away from singularities.

    Conditions, checked sample by sample in time order (at one sample in this order):

    1. outside the workspace of a leg (``A^2 + B^2 < C^2`` in eq. 2.61/2.63);
    2. near a serial singularity (type I): ``|sin(q_i2 - q_i1)| < margin`` for a leg;
    3. near a parallel singularity (type II): ``|sin(q12 - q22)| < parallel_margin``
       (default ``margin``).

    Parameters
    ----------
    t : ``(n,)`` [s];  X : ``(n, 2)`` [m];  margin : [-] (|sin| of the link angle).
    transmission : also return the transmission figure (``False``: only what is checked).

    Returns
    -------
    The :func:`singularity_measures` of the trajectory plus ``q`` (unwrapped, ``(n, 4)``),
    so a caller can report the minimum conditioning.

    Raises
    ------
    ReachError
        At the first offending sample, with a message such as
        ``"t = 0.1234 s, X = (0.1000, 0.2000) m: near serial singularity (type I) of the left
        leg, |sin(q12 - q11)| (value 0.012 < margin 0.05)"``.
    """
    Xa, _ = _as_points(X)
    ta = np.atleast_1d(np.asarray(t, dtype=float))
    if ta.shape != (Xa.shape[0],):
        raise InputError("t", f"expected shape ({Xa.shape[0]},), got {ta.shape}")
    if not margin >= 0.0:
        raise InputError("margin", f"must be >= 0, got {margin}")
    pm = margin if parallel_margin is None else float(parallel_margin)
    q, D = _igm_unchecked(robot, Xa)
    m = singularity_measures(robot, q, transmission=transmission)  # nan where unreachable
    n = Xa.shape[0]
    unreach = ~(D >= 0.0)  # (n, 2)
    ser = m["serial"] < margin  # nan compares False
    par = m["parallel"] < pm
    bad = unreach.any(axis=1) | ser.any(axis=1) | par
    if bad.any():
        k = int(np.argmax(bad))
        where = f"t = {ta[k]:.4f} s, X = ({Xa[k, 0]:.4f}, {Xa[k, 1]:.4f}) m: "
        if unreach[k].any():
            leg = int(np.argmax(unreach[k]))
            raise ReachError(where + _unreachable_reason(robot, Xa, k, leg))
        if ser[k].any():
            leg = int(np.argmax(ser[k]))
            i = leg + 1
            raise ReachError(
                where + f"near serial singularity (type I) of the {_LEG_NAMES[leg]} leg, "
                f"|sin(q{i}2 - q{i}1)| (value {m['serial'][k, leg]:.3g} < margin {margin:.3g})"
            )
        raise ReachError(
            where + f"near parallel singularity (type II), |sin(q12 - q22)| "
            f"(value {m['parallel'][k]:.3g} < margin {pm:.3g})"
        )
    if n > 1:
        q = np.unwrap(q, axis=0)
    m["q"] = q
    return m


def workspace_map(robot: Robot, xs: Any, ys: Any) -> dict[str, np.ndarray]:
    """Reachability and singularity figures on a grid (cf. figures 2.10-2.12).

    ``xs`` ``(nx,)`` and ``ys`` ``(ny,)`` [m].  Returns ``reachable`` (bool ``(ny, nx)``),
    ``serial`` (``(ny, nx)``, the smaller of the two legs' type I figures), ``parallel`` and
    ``transmission`` (``(ny, nx)``), nan where unreachable, plus ``serial_left`` and
    ``serial_right``.  Definitions as in :func:`singularity_measures`, in the working mode of
    ``robot``.
    """
    xa = np.asarray(xs, dtype=float).ravel()
    ya = np.asarray(ys, dtype=float).ravel()
    XX, YY = np.meshgrid(xa, ya)  # (ny, nx)
    pts = np.column_stack([XX.ravel(), YY.ravel()])
    q, D = _igm_unchecked(robot, pts)
    reach = (D >= 0.0).all(axis=1)
    m = singularity_measures(robot, q)
    shape = XX.shape

    def grid(v: np.ndarray) -> np.ndarray:
        return np.where(reach, v, np.nan).reshape(shape)

    return {
        "x": xa,
        "y": ya,
        "reachable": reach.reshape(shape),
        "serial": grid(np.min(m["serial"], axis=1)),
        "serial_left": grid(m["serial"][:, 0]),
        "serial_right": grid(m["serial"][:, 1]),
        "parallel": grid(m["parallel"]),
        "transmission": grid(m["transmission"]),
    }
