"""Natural frequencies, mode shapes and static deflection (section 2.3 of the thesis).

All functions take the robot and end-effector points ``X`` ``(npts, 2)`` (or ``(2,)``) [m],
build the undeformed configuration with :func:`adeptsim.kinematics.igm` and work with locked
actuators (``qd_a = 0``), the setting of eqs. 2.98-2.108.

* :func:`frequencies` / :func:`mode_shapes`: the generalized symmetric eigenproblem
  ``(K - omega^2 M_freq) u = 0`` (eq. 2.98) with ``M_freq`` of eq. 2.104.  Because ``K`` does
  not depend on the configuration, it is factored once, ``K = L L^T``, and every
  configuration is reduced to the standard problem ``L^-1 M_freq L^-T v = omega^-2 v``,
  solved for all points at once by :func:`numpy.linalg.eigh` on the stacked matrices (exact
  for any number of points; the batched path is what makes workspace grids fast).
* :func:`static_deflection`: eqs. 2.105-2.108 derived from the static equilibrium with locked
  actuators, ``K q_e = J_x^T F`` (plus gravity if asked for), then the end-effector
  displacement.  By default the displacement is evaluated with the *elastic geometric model*
  (section 2.2.2: the loops are closed again with the deformed links,
  :func:`~adeptsim.model.mechanism.solve_passive`), which reproduces Tables 2.5/2.6 to
  better than 0.08 % including their small asymmetry (e.g. at [0.5, 0.1] the printed
  cross-deflections are -14.053 um under Fx and -14.077 um under Fy; a linear compliance is
  symmetric by Maxwell-Betti and cannot give both).  ``linear=True`` gives ``dX = J_x q_e``.

Points out of reach, or at a type II singularity where the closure matrix ``A`` is singular,
raise :class:`~adeptsim.errors.ReachError`; with ``unreachable="nan"`` their rows are NaN
instead (for workspace maps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from adeptsim.errors import InputError, ReachError
from adeptsim.model import assembly
from adeptsim.model import mechanism as mech_mod
from adeptsim.model.mechanism import DEFAULT_SINGULAR_TOL, Mechanism, build_mechanism
from adeptsim.robot import Robot

__all__ = [
    "ModalResult",
    "modal_matrices",
    "frequencies",
    "mode_shapes",
    "static_deflection",
    "reachable",
    "CHUNK",
]

#: Configurations processed per batch (bounds memory at about 20 MB per batch).
CHUNK = 8192


@dataclass(frozen=True)
class ModalResult:
    """Result of :func:`mode_shapes`.

    frequencies : ``(npts, k)`` [Hz], lowest first.
    shapes : ``(npts, n_e, k)`` elastic mode shapes ``u`` in ``q_e`` order, mass-normalised
        (``u^T M_freq u = 1`` [1/kg]), sign fixed so that the largest component is positive.
    end_effector : ``(npts, 2, k)`` end-effector motion ``J_x u`` of each mode.
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    end_effector: np.ndarray


def _points(X) -> tuple[np.ndarray, bool]:
    arr = np.asarray(X, dtype=float)
    if arr.shape == (2,):
        return arr[None, :], True
    if arr.ndim == 2 and arr.shape[1] == 2:
        return arr, False
    raise InputError("X", f"expected shape (npts, 2) or (2,), got {arr.shape}")


def reachable(robot: Robot, X) -> np.ndarray:
    """Boolean mask ``(npts,)``: both legs reach ``X`` (``|l1 - l2| <= |X - base_i| <= l1 + l2``).

    The annulus condition is the reach condition ``A^2 + B^2 >= C^2`` of eqs. 2.61/2.63 in
    geometric form; a relative margin of 1e-12 keeps boundary points out so that
    :func:`adeptsim.kinematics.igm` never disagrees.
    """
    Xa, _ = _points(X)
    l1, l2 = robot.proximal.length, robot.distal.length
    lo, hi = abs(l1 - l2) * (1 + 1e-12), (l1 + l2) * (1 - 1e-12)
    ok = np.isfinite(Xa).all(axis=1)
    for b in (-robot.base_offset, robot.base_offset):
        r = np.hypot(Xa[:, 0] - b, Xa[:, 1])
        ok &= (r >= lo) & (r <= hi)
    return ok


def _check_mode(unreachable: str) -> None:
    if unreachable not in ("raise", "nan"):
        raise InputError("unreachable", f"must be 'raise' or 'nan', got {unreachable!r}")


def _reach_message(robot: Robot, Xa: np.ndarray, k: int, offset: int = 0) -> str:
    l1, l2 = robot.proximal.length, robot.distal.length
    for leg, b in (("left", -robot.base_offset), ("right", robot.base_offset)):
        r = float(np.hypot(Xa[k, 0] - b, Xa[k, 1]))
        if not abs(l1 - l2) < r < l1 + l2:
            return (f"point {offset + k}, X = ({Xa[k, 0]:.4f}, {Xa[k, 1]:.4f}) m: out of reach of the "
                    f"{leg} leg (|X - base| = {r:.4f} m, reach ({abs(l1 - l2):.4f}, {l1 + l2:.4f}) m)")
    return f"point {offset + k}, X = ({Xa[k, 0]:.4f}, {Xa[k, 1]:.4f}) m: out of reach"


def _configurations(mech: Mechanism, Xa: np.ndarray, unreachable: str, singular_tol: float, offset: int = 0):
    """Mask of usable points and, for them, their indices, ``q_a``, ``q_p`` and ``J_e``.

    ``offset`` is added to point indices in error messages (batched callers).
    """
    robot = mech.robot
    ok = reachable(robot, Xa)
    if unreachable == "raise" and not ok.all():
        raise ReachError(_reach_message(robot, Xa, int(np.argmin(ok)), offset))
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return ok, idx, np.zeros((0, 2)), np.zeros((0, 8)), np.zeros((0, 8, mech.n_e))
    qa, qp = mech_mod.rigid_configuration(robot, Xa[idx])
    A, B, _ = mech_mod.closure_jacobians(mech, qa, None, qp)
    s = mech_mod.parallel_measure(A)
    good = s >= singular_tol
    if unreachable == "raise" and not good.all():
        j = int(np.argmin(good))
        k = int(idx[j])
        raise ReachError(
            f"point {offset + k}, X = ({Xa[k, 0]:.4f}, {Xa[k, 1]:.4f}) m: parallel (type II) singularity, "
            f"the distal links are aligned (|sin(q12 - q22)| = {s[j]:.3g} < {singular_tol:.3g}); "
            "the loop-closure matrix A of eq. 2.93 is singular"
        )
    if not good.all():
        ok[idx[~good]] = False
        idx, qa, qp, A, B = idx[good], qa[good], qp[good], A[good], B[good]
    J_e = -np.linalg.solve(A, B)
    return ok, idx, qa, qp, J_e


def _n_modes(n, n_e: int) -> int:
    if n is None:
        return n_e
    if isinstance(n, bool) or int(n) != n or not 1 <= n <= n_e:
        raise InputError("n", f"number of frequencies must be 1..{n_e}, got {n!r}")
    return int(n)


@dataclass(frozen=True, eq=False)
class _Reducer:
    L_inv: np.ndarray  # L^-1, K = L L^T

    @classmethod
    def of(cls, K: np.ndarray) -> "_Reducer":
        L = scipy.linalg.cholesky(K, lower=True)
        return cls(scipy.linalg.solve_triangular(L, np.eye(K.shape[0]), lower=True))

    def solve(self, Mf: np.ndarray, k: int, vectors: bool):
        """Lowest ``k`` of ``K u = w^2 Mf u`` for stacked ``Mf`` ``(n, ne, ne)``."""
        H = self.L_inv @ Mf @ self.L_inv.T
        H = 0.5 * (H + np.swapaxes(H, 1, 2))
        if not vectors:
            mu = np.linalg.eigvalsh(H)[:, ::-1][:, :k]  # largest 1/w^2 first
            return np.sqrt(1.0 / mu) / (2 * np.pi), None
        mu, V = np.linalg.eigh(H)
        mu, V = mu[:, ::-1][:, :k], V[:, :, ::-1][:, :, :k]
        U = np.einsum("ji,njk->nik", self.L_inv, V) / np.sqrt(mu)[:, None, :]  # L^-T v / sqrt(mu)
        return np.sqrt(1.0 / mu) / (2 * np.pi), U


def modal_matrices(robot: Robot, X, payload: float = 0.0, *, singular_tol: float = DEFAULT_SINGULAR_TOL):
    """``(M_freq (npts, n_e, n_e), K (n_e, n_e))`` of eq. 2.98 at points ``X`` (all must be usable)."""
    Xa, single = _points(X)
    mech = build_mechanism(robot)
    _, _, qa, qp, J_e = _configurations(mech, Xa, "raise", singular_tol)
    Mf = assembly.frequency_mass_matrix(mech, qa, None, qp, payload, J_e=J_e)
    return (Mf[0] if single else Mf), mech.stiffness


def _modal(robot, X, payload, n, unreachable, singular_tol, vectors):
    _check_mode(unreachable)
    Xa, single = _points(X)
    mech = build_mechanism(robot)
    k = _n_modes(n, mech.n_e)
    payload = mech_mod._tool(payload)
    red = _Reducer.of(np.asarray(mech.stiffness))
    npts = Xa.shape[0]
    f = np.full((npts, k), np.nan)
    U = np.full((npts, mech.n_e, k), np.nan) if vectors else None
    E = np.full((npts, 2, k), np.nan) if vectors else None
    for s in range(0, npts, CHUNK):
        sl = slice(s, min(s + CHUNK, npts))
        ok, idx, qa, qp, J_e = _configurations(mech, Xa[sl], unreachable, singular_tol, offset=s)
        if idx.size == 0:
            continue
        Mf = assembly.frequency_mass_matrix(mech, qa, None, qp, payload, J_e=J_e)
        fk, Uk = red.solve(Mf, k, vectors)
        f[s + idx] = fk
        if vectors:
            # fix the sign: largest-magnitude component positive
            big = np.take_along_axis(Uk, np.argmax(np.abs(Uk), axis=1)[:, None, :], axis=1)
            Uk = Uk * np.sign(big)
            U[s + idx] = Uk
            E[s + idx] = J_e[:, 6:8, :] @ Uk
    if single:
        return f[0], (None if not vectors else (U[0], E[0]))
    return f, (None if not vectors else (U, E))


def frequencies(
    robot: Robot, X, payload: float = 0.0, n: int | None = None, *,
    unreachable: str = "raise", singular_tol: float = DEFAULT_SINGULAR_TOL,
) -> np.ndarray:
    """Natural frequencies with locked actuators, eqs. (2.98) and (2.104).

    Parameters
    ----------
    robot:
        Geometry, material, number of modes per link, working mode.
    X:
        End-effector points ``(npts, 2)`` or ``(2,)`` [m].
    payload:
        Point mass at the end effector [kg] (section 2.3.2, figure 2.13).
    n:
        Number of frequencies to return (default all ``n_e``).
    unreachable:
        ``"raise"`` (default): :class:`ReachError` for a point out of reach or at a type II
        singularity; ``"nan"``: such rows are NaN.
    singular_tol:
        Threshold on :func:`~adeptsim.model.mechanism.parallel_measure`.

    Returns
    -------
    ``(npts, n)`` [Hz], lowest first (``(n,)`` for a single point).
    """
    f, _ = _modal(robot, X, payload, n, unreachable, singular_tol, vectors=False)
    return f


def mode_shapes(
    robot: Robot, X, payload: float = 0.0, n: int | None = None, *,
    unreachable: str = "raise", singular_tol: float = DEFAULT_SINGULAR_TOL,
) -> ModalResult:
    """Frequencies and mass-normalised mode shapes (eq. 2.98); see :class:`ModalResult`.

    Arguments as :func:`frequencies`.  For a single ``(2,)`` point the leading axis is dropped.
    """
    f, (U, E) = _modal(robot, X, payload, n, unreachable, singular_tol, vectors=True)
    return ModalResult(frequencies=f, shapes=U, end_effector=E)


def static_deflection(
    robot: Robot, X, load, payload: float = 0.0, *,
    gravity=None, linear: bool = False, singular_tol: float = DEFAULT_SINGULAR_TOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Static end-effector deflection under a load, eqs. (2.105)-(2.108), actuators locked.

    The equilibrium of ``1/2 q_e^T K q_e - F . X(q_e)`` over the independent elastic
    coordinates gives ``K q_e = J_x^T F`` with ``J_x`` the ``(x, y)`` rows of ``J_e``
    (eqs. 2.106-2.108 with their signs garbled: ``tau_e = -J_e F_load`` of the print is
    ``J_e^T`` acting on the load, ``B^T A^-T F`` of eq. 2.107 has the opposite sign).

    Parameters
    ----------
    X:
        End-effector points ``(npts, 2)`` or ``(2,)`` [m].
    load:
        Force on the end effector ``(2,)`` or ``(npts, 2)`` [N].
    payload:
        Point mass at the end effector [kg]; it only matters with ``gravity``.
    gravity:
        Optional gravitational acceleration ``(2,)`` [m/s^2]; then the weights of the links and
        the tool are added to the load (``Q_e + J_e^T Q_p``, eqs. 2.30-2.33).  The thesis ignores
        gravity for Tables 2.5/2.6 (``None``, the default).
    linear:
        ``False`` (default): ``dX = X(q_a, q_e) - X(q_a, 0)`` with the loops closed again with the
        deformed links (elastic geometric model, section 2.2.2), as the thesis's tables do;
        ``True``: ``dX = J_x q_e``.

    Returns
    -------
    ``dX`` ``(npts, 2)`` [m] and ``q_e`` ``(npts, n_e)`` [m] (leading axis dropped for ``(2,)``).
    """
    Xa, single = _points(X)
    npts = Xa.shape[0]
    F = np.asarray(load, dtype=float)
    if F.shape == (2,):
        F = np.broadcast_to(F, (npts, 2))
    elif F.shape != (npts, 2):
        raise InputError("load", f"expected shape (2,) or ({npts}, 2) [N], got {np.shape(load)}")
    mech = build_mechanism(robot)
    _, _, qa, qp, J_e = _configurations(mech, Xa, "raise", singular_tol)
    Jx = J_e[:, 6:8, :]
    tau = np.einsum("nai,na->ni", Jx, F)
    if gravity is not None:
        Q = assembly.gravity_forces(mech, qa, None, qp, gravity, payload)
        tau += Q[:, mech.e_slice] + np.einsum("npi,np->ni", J_e, Q[:, mech.p_slice])
    else:
        mech_mod._tool(payload)  # validate
    cho = scipy.linalg.cho_factor(np.asarray(mech.stiffness))
    q_e = scipy.linalg.cho_solve(cho, tau.T).T
    if linear:
        dX = np.einsum("nai,ni->na", Jx, q_e)
    else:
        qp_def = mech_mod.solve_passive(mech, qa, q_e, qp, singular_tol=singular_tol)
        dX = qp_def[:, 6:8] - qp[:, 6:8]
    if single:
        return dX[0], q_e[0]
    return dX, q_e
