"""Integration grid and desired motion of a simulation (chapter 4).

``dt=None`` means ``DEFAULT_DT``.  The trajectory samples are always grid nodes: if ``dt`` is
at least the sample spacing ``h_s``, every ``m = floor(dt / h_s)``-th sample is used (and the
last); otherwise each sample interval is cut into ``ceil(h_s / dt)`` equal steps and the
desired motion between samples is the quintic Hermite interpolant of the sampled position,
velocity and acceleration.  The hold window uses the same step; its length is rounded to a
whole number of steps.  ``DEFAULT_DT = 50 us`` (20 kHz, the case default sampling rate) is
converged: halving it changes the peak torque by < 0.1 %, the peak deflection by < 0.5 % and
the residual amplitude by < 1 % on the four thesis simulation sets
(``tests/test_dynamics.py``).  The thesis ran at 10 MHz.

Acceleration jumps (trapezoid and bang-bang laws, and the end of the cycle) are carried as
a repeated time node holding the left and the right limit
(:mod:`~adeptsim.dynamics.integrators`): the result arrays then contain that time twice.
:func:`adeptsim.trajectory.sample_trajectory` samples a breakpoint with the piece before it
(left limit); a jump at a sample ``k`` is recognised from the sampled velocity, whose
increment over ``[t_k, t_k+1]`` gives the right limit ``A_k+ = 2 (V_k+1 - V_k) / h - A_k+1``
(exact to O(h^2) for an acceleration that is smooth on each side).  It is taken as a jump if
``A_k+`` differs from ``A_k`` by more than ``JUMP_TOL`` of the peak acceleration and agrees with
``A_k+1`` (jump at the node, not inside the interval); a jump strictly inside an interval is
left to the scheme (smeared over one step).  The end of the cycle is always a jump to rest.
"""

from __future__ import annotations

import math

import numpy as np

from adeptsim.checks import number
from adeptsim.errors import InputError

__all__ = ["desired_motion", "distinct_runs", "DEFAULT_DT", "DEFAULT_HOLD_TIME", "JUMP_TOL"]

#: Default integration step [s] (converged, see the module docstring).
DEFAULT_DT = 5e-5
#: Default hold window after t_f [s].
DEFAULT_HOLD_TIME = 0.2
#: Relative size (of the peak acceleration) of a jump recognised at a sample.
JUMP_TOL = 1e-2


_HERMITE = np.array([  # quintic Hermite basis, coefficients of u^0..u^5
    [1, 0, 0, -10, 15, -6],      # p0
    [0, 1, 0, -6, 8, -3],        # h v0
    [0, 0, 0.5, -1.5, 1.5, -0.5],  # h^2 a0
    [0, 0, 0, 10, -15, 6],       # p1
    [0, 0, 0, -4, 7, -3],        # h v1
    [0, 0, 0, 0.5, -1, 0.5],     # h^2 a1
], dtype=float)


def _hermite(u, h, p0, v0, a0, p1, v1, a1):
    """Quintic Hermite interpolant at ``u`` in [0, 1] (arrays (n,), values (n, 2))."""
    pw = np.stack([u**k for k in range(6)], axis=1)                               # (n, 6)
    dpw = np.stack([k * u ** max(k - 1, 0) for k in range(6)], axis=1)
    ddpw = np.stack([k * (k - 1) * u ** max(k - 2, 0) for k in range(6)], axis=1)
    hh = h[:, None]
    coef = np.stack([p0, hh * v0, hh**2 * a0, p1, hh * v1, hh**2 * a1], axis=1)   # (n, 6, 2)
    out = []
    for w in (pw, dpw, ddpw):
        out.append(np.einsum("nk,bk,nbd->nd", w, _HERMITE, coef))
    return out[0], out[1] / hh, out[2] / hh**2


def _traj_arrays(traj) -> tuple[np.ndarray, ...]:
    try:
        t = np.asarray(traj.t, dtype=float).ravel()
        X = np.asarray(traj.position, dtype=float)
        V = np.asarray(traj.velocity, dtype=float)
        A = np.asarray(traj.acceleration, dtype=float)
    except AttributeError as exc:
        raise InputError("trajectory", f"needs t, position, velocity and acceleration ({exc})") from None
    n = t.shape[0]
    for name, arr in (("position", X), ("velocity", V), ("acceleration", A)):
        if arr.shape != (n, 2):
            raise InputError("trajectory", f"{name} has shape {arr.shape}, expected ({n}, 2)")
        if not np.all(np.isfinite(arr)):
            raise InputError("trajectory", f"{name} is not finite")
    if n < 2 or not np.all(np.diff(t) > 0):
        raise InputError("trajectory", "needs at least 2 samples at increasing times")
    return t, X, V, A


def _one_sided(t, V, A):
    """Left and right acceleration limits at the samples (module docstring, *Time grid*).

    On ``[t_k, t_k+1]`` the trapezoid rule misses the velocity increment by
    ``m = V_k+1 - V_k - h (A_k + A_k+1) / 2``; for an acceleration that jumps by ``D`` at
    ``t_k + phi h`` (smooth on either side) ``2 m / h = D (1 - 2 phi)``.  Where ``|2 m / h|``
    exceeds ``JUMP_TOL`` of the peak acceleration the jump is moved to the nearer node: the
    right limit at ``t_k`` becomes ``A_k + 2 m / h`` (``phi < 1/2``) or the left limit at
    ``t_k+1`` becomes ``A_k+1 + 2 m / h`` (``phi > 1/2``).  Either way the trapezoid rule then
    reproduces the sampled velocity increment exactly, and for a jump at a node (the thesis
    cases, where a breakpoint is sampled with the piece before it) the limit is exact to O(h^2).
    """
    Am, Ap = A.copy(), A.copy()
    peak = max(float(np.max(np.linalg.norm(A, axis=1))), 1e-300)
    h = np.diff(t)[:, None]
    delta = 2.0 * (V[1:] - V[:-1]) / h - (A[1:] + A[:-1])
    big = np.linalg.norm(delta, axis=1) > JUMP_TOL * peak
    jumps = []
    for k in np.flatnonzero(big):
        d = A[k + 1] - A[k]
        if float(delta[k] @ d) >= 0.0:
            Ap[k] = A[k] + delta[k]
            jumps.append(int(k))
        else:
            Am[k + 1] = A[k + 1] + delta[k]
            jumps.append(int(k) + 1)
    return Am, Ap, sorted(set(jumps))


def desired_motion(traj, *, hold_time: float = DEFAULT_HOLD_TIME, dt: float | None = None) -> dict:
    """Desired motion on the integration grid (module docstring, *Time grid*).

    Returns a dict with ``t (n,)``, ``X``, ``V``, ``A`` ``(n, 2)``, ``i_f`` (node of ``t_f``,
    left limit), ``h`` (step [s]), ``jump_times`` and ``uniform`` (bool mask, one node per time).
    """
    ts, Xs, Vs, As = _traj_arrays(traj)
    step = number(DEFAULT_DT if dt is None else dt, "dt", "s")
    settle = number(hold_time, "hold_time", "s", strict=False)
    peakV = max(float(np.max(np.linalg.norm(Vs, axis=1))), 1e-300)
    if np.linalg.norm(Vs[-1]) > 1e-6 * peakV:
        raise InputError("trajectory", f"does not end at rest (|V(t_f)| = {np.linalg.norm(Vs[-1]):.3g} m/s)")
    Am, Ap, jumps = _one_sided(ts, Vs, As)
    hs = float(np.median(np.diff(ts)))
    if step >= hs * (1 - 1e-9):
        m = max(1, int(math.floor(step / hs * (1 + 1e-9))))
        if m == 1:                                     # the samples are the grid (copied: never the caller's)
            t, X, V, Al, Ar = ts.copy(), Xs.copy(), Vs.copy(), Am, Ap
        else:
            keep = np.arange(0, ts.size, m)
            if keep[-1] != ts.size - 1:
                keep = np.append(keep, ts.size - 1)
            t, X, V, Al, Ar = ts[keep], Xs[keep], Vs[keep], Am[keep], Ap[keep]
        h = hs * m
    else:
        p = int(math.ceil(hs / step * (1 - 1e-9)))
        hk = np.diff(ts)
        sub = np.maximum(1, np.ceil(hk / hs * p - 1e-9).astype(int))
        k_of = np.repeat(np.arange(ts.size - 1), sub)
        j_of = np.concatenate([np.arange(s) for s in sub])
        u = j_of / np.repeat(sub, sub)
        inner = j_of > 0
        k = k_of[inner]
        Xi, Vi, Ai = _hermite(u[inner], hk[k], Xs[k], Vs[k], Ap[k], Xs[k + 1], Vs[k + 1], Am[k + 1])
        tt = np.concatenate([ts[k_of] + u * hk[k_of], ts[-1:]])
        X = np.concatenate([np.where(inner[:, None], 0.0, Xs[k_of]), Xs[-1:]])
        V = np.concatenate([np.where(inner[:, None], 0.0, Vs[k_of]), Vs[-1:]])
        Al = np.concatenate([np.where(inner[:, None], 0.0, Am[k_of]), Am[-1:]])
        Ar = np.concatenate([np.where(inner[:, None], 0.0, Ap[k_of]), Ap[-1:]])
        idx = np.flatnonzero(np.concatenate([inner, [False]]))
        X[idx], V[idx], Al[idx], Ar[idx] = Xi, Vi, Ai, Ai
        t = tt
        h = hs / p
    # hold window: at rest at the place point; jump to rest at t_f
    n_hold = int(round(settle / h))
    t_f = float(t[-1])
    Ar[-1] = 0.0
    if n_hold:
        th = t_f + h * np.arange(1, n_hold + 1)
        t = np.concatenate([t, th])
        X = np.concatenate([X, np.repeat(X[-1:], n_hold, axis=0)])
        V = np.concatenate([V, np.zeros((n_hold, 2))])
        Al = np.concatenate([Al, np.zeros((n_hold, 2))])
        Ar = np.concatenate([Ar, np.zeros((n_hold, 2))])
    i_f_single = t.size - 1 - n_hold
    # expand nodes whose limits differ into two nodes (left, then right)
    peak = max(float(np.max(np.linalg.norm(Al, axis=1))), 1e-300)
    dup = np.linalg.norm(Ar - Al, axis=1) > 1e-12 * peak
    dup[0] = False                                     # t = 0 starts with the right limit
    jump_times = t[dup].tolist()
    if dup.any():
        rep = np.where(dup, 2, 1)
        pos = np.repeat(np.arange(t.size), rep)
        first = np.concatenate([[True], pos[1:] != pos[:-1]])
        A_out = np.where(first[:, None], Al[pos], Ar[pos])
        i_f = int(np.flatnonzero(pos == i_f_single)[0])
        t, X, V = t[pos], X[pos], V[pos]
    else:                                              # one node per time (a smooth law): no gathers
        first = np.ones(t.size, dtype=bool)
        A_out = Al.copy()
        i_f = i_f_single
    A_out[0] = Ar[0]
    return {"t": t, "X": X, "V": V, "A": A_out, "i_f": i_f, "h": h, "t_f": t_f,
            "jump_times": jump_times, "uniform": first, "n_hold": n_hold}


def distinct_runs(*columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs of equal consecutive samples (the hold window repeats one sample at rest): the mask
    ``new (n,)`` of each run's first sample and the index ``idx (n,)`` of each sample's run, so
    that ``values[new][idx]`` are the values of all samples.  ``columns``: arrays ``(n, ...)``
    compared together, row by row, exactly."""
    key = np.concatenate([np.asarray(c).reshape(len(c), -1) for c in columns], axis=1)
    new = np.ones(key.shape[0], dtype=bool)
    new[1:] = np.any(key[1:] != key[:-1], axis=1)
    return new, np.cumsum(new) - 1
