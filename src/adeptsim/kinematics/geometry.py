"""Rigid inverse and direct geometric models of the five-bar, eqs. (2.58)-(2.65) (section
2.2.1 of the thesis); conventions in :mod:`adeptsim.kinematics`.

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
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adeptsim.errors import InputError, ReachError
from adeptsim.kinematics._arrays import _as_points, _out
from adeptsim.robot import Robot

__all__ = ["igm", "dgm"]

_LEG_NAMES = ("left", "right")


def _eps(robot: Robot) -> tuple[int, int]:
    eps = tuple(int(e) for e in robot.working_mode)
    if len(eps) != 2 or any(e not in (-1, 1) for e in eps):
        raise InputError("working_mode", f"must be two signs (+1 or -1), got {robot.working_mode}")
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
