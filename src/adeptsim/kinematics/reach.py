"""Distance to the singularities, reach checks along a trajectory and workspace maps of the
five-bar (section 2.3.2 of the thesis, figures 2.10-2.12); conventions in
:mod:`adeptsim.kinematics`."""

from __future__ import annotations

from typing import Any

import numpy as np

from adeptsim.errors import InputError, ReachError
from adeptsim.kinematics._arrays import _as_joints, _as_points
from adeptsim.kinematics.geometry import _LEG_NAMES, _igm_unchecked, _unreachable_reason
from adeptsim.robot import Robot

__all__ = ["singularity_measures", "check_reachable", "workspace_map", "DEFAULT_MARGIN"]

#: Default margin on the singularity measures of :func:`check_reachable` (|sin| of the
#: angle between the links, i.e. about 2.9 degrees from a singular configuration).
DEFAULT_MARGIN = 0.05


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
