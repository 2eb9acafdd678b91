"""Implicit structural time integration: Newmark's average-acceleration scheme.

The elastic coordinates are stiff (the axial mode near 1.9 kHz is ten times the bending
modes), so an explicit scheme would need steps far below what the vibration of interest
requires.  Newmark's method with ``beta = 1/4``, ``gamma = 1/2`` (the trapezoidal rule,
"constant average acceleration") is implicit, unconditionally stable, second-order accurate,
has no numerical damping (for a linear time-invariant system it conserves
``1/2 v^T M v + 1/2 x^T K x`` exactly) and its only error is a period elongation of about
``(omega h)^2 / 12``.  For ``M x'' + C x' + K x = f`` on the step ``t_k -> t_k+1 = t_k + h``::

    x_k+1 = x_k + h v_k + h^2 ((1/2 - beta) a_k + beta a_k+1)
    v_k+1 = v_k + h ((1 - gamma) a_k + gamma a_k+1)
    M_k+1 a_k+1 + C v_k+1 + K x_k+1 = f_k+1

Discontinuities
---------------
A repeated time (``h = 0``) is allowed: the step leaves ``x`` and ``v`` unchanged and
recomputes ``a`` from the equation with the new ``f`` -- the switch from the left to the
right limit of a forcing that jumps at a node (the jumps of the trapezoid and bang-bang
laws).  Without it, a jump between two nodes is smeared over one step (a first-order time
shift of ``h/2``, while the amplitude error stays second order).

:func:`newmark_ltv` solves linear time-varying systems with all matrices known in advance
(the linearised inverse dynamic model): the step is written as the linear recurrence
``z_k+1 = Phi_k z_k + g_k`` on ``z = (x, v, a)``; ``Phi_k`` and ``g_k`` are formed for a block
of steps at once (batched numpy), so the Python loop is one small matrix-vector product per
step.

The recurrence itself is sequential (step k+1 needs step k), which numpy cannot vectorise: it
runs in a small C extension (``engine/newmark.c``, one LU solve of the ``m x m`` effective matrix per
step, built at install time) and falls back to the numpy transition-matrix loop above when the
extension is not built (``ENGINE`` says which is in use).  Both compute the same Newmark
solution (``tests/test_dynamics.py`` compares them).
"""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

__all__ = ["BETA", "GAMMA", "newmark_ltv", "BLOCK", "ENGINE"]

try:  # the compiled recurrence (module docstring); absent if the install had no C compiler
    from adeptsim.dynamics import _engine as _newmark
except ImportError:  # pragma: no cover - depends on the build
    _newmark = None

#: ``"c"`` when the compiled recurrence is in use, else ``"numpy"``.
ENGINE = "c" if _newmark is not None else "numpy"

#: Newmark parameters of the average-acceleration (trapezoidal) scheme.
BETA = 0.25
GAMMA = 0.5
#: Steps whose transition matrices are formed at once.
BLOCK = 2048


def newmark_ltv(t, M, K, f, x0, v0, *, C=None, index=None, beta: float = BETA, gamma: float = GAMMA,
                progress=None, engine: str | None = None, symmetric: bool | None = None, offset: int = 0):
    """Integrate ``M(t) x'' + C x' + K x = f(t)`` by Newmark's method (module docstring).

    Parameters
    ----------
    t : ``(n,)`` non-decreasing times [s] (repeated times: see the module docstring).
    M : ``(n, m, m)`` mass matrices at the nodes (positive definite), or ``(u, m, m)`` with
        ``index`` ``(n,)`` giving the row of ``M`` of each node (nodes of one configuration,
        e.g. the hold window, share one matrix).
    K : ``(m, m)`` or ``(n, m, m)`` stiffness; C : ``(m, m)``, ``(n, m, m)`` damping or ``None``
        (time-varying matrices at the nodes; they need not be symmetric).
    f : ``(n, m)`` forces at the nodes.
    x0, v0 : ``(m,)`` initial state; the initial acceleration follows from the equation.
    progress : optional ``progress(fraction)`` callable.
    engine : ``"c"`` or ``"numpy"``; ``None`` means ``ENGINE``.
    offset : the mass matrix of a node is ``M[row, offset:offset + m, offset:offset + m]`` (``m``
        from ``f``), so that a block of a larger matrix is read in place.
    symmetric : the caller's word that ``M``, ``K``, ``C`` are symmetric (the compiled step then
        factorises by Cholesky); ``None``: checked here.

    Returns
    -------
    x, v, a : ``(n, m)`` each.

    Notes
    -----
    One step on ``z = (x, v, a)`` is ``z_k+1 = Phi_k z_k + b_k G_k f_k+1`` with
    ``G_k = (M_k+1 + gamma h C + beta h^2 K)^-1``, ``b = (beta h^2 I, gamma h I, I)`` and
    ``Phi_k = [L; 0] - b G_k [K, C] L``, ``L`` the predictor ``(x + h v + h^2 (1/2 - beta) a,
    v + h (1 - gamma) a)``; the ``Phi_k`` are formed in blocks of ``BLOCK`` steps.
    """
    t = np.asarray(t, dtype=float)
    M = np.asarray(M, dtype=float)
    f = np.asarray(f, dtype=float)
    n = t.shape[0]
    m = f.shape[-1] if f.ndim == 2 else M.shape[-1]
    Mfull = M
    if offset or M.shape[-1] != m:
        if not (0 <= offset and offset + m <= M.shape[-1] and M.ndim == 3 and M.shape[1] == M.shape[2]):
            raise InputError("offset", f"block [{offset}, {offset + m}) does not fit M {M.shape}")
        M = M[:, offset:offset + m, offset:offset + m]
    idx = np.arange(n) if index is None else np.asarray(index, dtype=np.int64)
    if idx.shape != (n,) or M.ndim != 3 or (idx.size and not 0 <= idx.min() <= idx.max() < M.shape[0]):
        raise InputError("index", f"expected {n} rows of M ({M.shape[0]} given)")
    if M.shape[1:] != (m, m) or f.shape != (n, m):
        raise InputError("M", f"expected M ({n}, {m}, {m}) and f ({n}, {m}), got {M.shape} and {f.shape}")
    h_all = np.diff(t)
    if np.any(h_all < 0) or not np.all(np.isfinite(h_all)):
        raise InputError("t", "times must be finite and non-decreasing")
    K = np.asarray(K, dtype=float)
    Cm = np.zeros((m, m)) if C is None else np.asarray(C, dtype=float)
    for name, arr in (("K", K), ("C", Cm)):
        if arr.shape not in ((m, m), (n, m, m)):
            raise InputError(name, f"expected shape ({m}, {m}) or ({n}, {m}, {m}), got {arr.shape}")
    Kt = K if K.ndim == 3 else None
    Ct = Cm if Cm.ndim == 3 else None
    I = np.eye(m)
    z = np.empty((n, 3 * m))
    z[0, :m] = x0
    z[0, m:2 * m] = v0
    K0 = K[0] if Kt is not None else K
    C0 = Cm[0] if Ct is not None else Cm
    z[0, 2 * m:] = np.linalg.solve(M[idx[0]], f[0] - C0 @ v0 - K0 @ x0)
    use_c = (engine or ENGINE) == "c" and _newmark is not None
    if use_c:
        Kc = np.ascontiguousarray(K, dtype=float)
        Cc = np.ascontiguousarray(Cm, dtype=float)
        Mc = np.ascontiguousarray(Mfull)
        sym = symmetric if symmetric is not None else (
            np.array_equal(Mc, np.swapaxes(Mc, -1, -2)) and np.array_equal(Kc, np.swapaxes(Kc, -1, -2))
            and np.array_equal(Cc, np.swapaxes(Cc, -1, -2)))
        flags = int(sym) | (2 * int(not np.any(Cc)))
        bad = _newmark.newmark(np.ascontiguousarray(h_all), np.ascontiguousarray(idx), Mc, Kc, Cc,
                               np.ascontiguousarray(f), z, m, int(Kt is not None), int(Ct is not None),
                               float(beta), float(gamma), flags, Mc.shape[-1], offset if Mc.shape[-1] != m else 0)
        if bad >= 0:
            raise np.linalg.LinAlgError(f"singular effective matrix at node {bad} (t = {t[bad]:.6g} s)")
        if progress is not None:
            progress(1.0)
        return (np.ascontiguousarray(z[:, :m]), np.ascontiguousarray(z[:, m:2 * m]),
                np.ascontiguousarray(z[:, 2 * m:]))
    zk = z[0].copy()
    if index is not None:
        M = M[idx]
    for s in range(0, n - 1, BLOCK):
        e = min(s + BLOCK, n - 1)                        # steps s..e-1 go from node k to k+1
        h = h_all[s:e][:, None, None]
        b = h.shape[0]
        cx, cv = beta * h * h, gamma * h
        Kb = K if Kt is None else Kt[s + 1:e + 1]
        Cb = Cm if Ct is None else Ct[s + 1:e + 1]
        G = np.linalg.inv(M[s + 1:e + 1] + cv * Cb + cx * Kb)
        GK = G @ Kb
        GC = G @ Cb
        # G [K, C] L = [G K, h G K + G C, h^2 (1/2 - beta) G K + h (1 - gamma) G C]
        B0, B1, B2 = GK, h * GK + GC, h * h * (0.5 - beta) * GK + h * (1.0 - gamma) * GC
        Phi = np.zeros((b, 3 * m, 3 * m))
        # [L; 0]
        Phi[:, :m, :m] = I
        Phi[:, :m, m:2 * m] = h * I
        Phi[:, :m, 2 * m:] = h * h * (0.5 - beta) * I
        Phi[:, m:2 * m, m:2 * m] = I
        Phi[:, m:2 * m, 2 * m:] = h * (1.0 - gamma) * I
        for r, c in ((slice(0, m), cx), (slice(m, 2 * m), cv), (slice(2 * m, 3 * m), 1.0)):
            Phi[:, r, :m] -= c * B0
            Phi[:, r, m:2 * m] -= c * B1
            Phi[:, r, 2 * m:] -= c * B2
        Gf = (G @ f[s + 1:e + 1, :, None])[:, :, 0]
        g = np.concatenate([cx[:, :, 0] * Gf, cv[:, :, 0] * Gf, Gf], axis=1)
        out = z[s + 1:e + 1]
        for k in range(b):
            zk = Phi[k] @ zk + g[k]
            out[k] = zk
        if progress is not None:
            progress(e / max(n - 1, 1))
    return (np.ascontiguousarray(z[:, :m]), np.ascontiguousarray(z[:, m:2 * m]),
            np.ascontiguousarray(z[:, 2 * m:]))
