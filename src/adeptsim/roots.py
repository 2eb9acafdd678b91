"""A scalar root finder for the core (no scipy.optimize on the simulation path).

``scipy.optimize`` takes about two seconds to import with scipy 1.17, longer than a whole
simulation; the core needs only bracketed roots of smooth scalar functions (the clamped-free
mode eigenvalues, the time at which the path parameter reaches a path breakpoint), for which
bisection to the same tolerance as :func:`scipy.optimize.brentq` is exact enough and cheap
(about 50 evaluations).  ``tests/test_model_shape_functions.py`` checks it against brentq.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

__all__ = ["bracketed_root", "bracketed_roots"]


def bracketed_root(f: Callable[[float], float], a: float, b: float, *, xtol: float = 1e-15,
                   rtol: float = 4 * np.finfo(float).eps, maxiter: int = 1100) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign, by bisection
    down to adjacent floating-point numbers (at least as close as :func:`scipy.optimize.brentq`
    with ``xtol``, ``rtol``; these only bound the work here)."""
    fa, fb = float(f(a)), float(f(b))
    if fa == 0.0:
        return float(a)
    if fb == 0.0:
        return float(b)
    if not (math.copysign(1.0, fa) != math.copysign(1.0, fb)):
        raise ValueError(f"f({a}) and f({b}) have the same sign")
    lo, hi = float(a), float(b)
    for _ in range(maxiter):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi) or hi - lo <= 1e-3 * (xtol + rtol * abs(mid)):
            return mid
        fm = float(f(mid))
        if fm == 0.0:
            return mid
        if math.copysign(1.0, fm) == math.copysign(1.0, fa):
            lo, fa = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def bracketed_roots(f: Callable[[np.ndarray, np.ndarray], np.ndarray], a, b, *, xtol: float = 1e-15,
                    rtol: float = 4 * np.finfo(float).eps, maxiter: int = 1100) -> np.ndarray:
    """:func:`bracketed_root` of many brackets ``[a_i, b_i]`` at once: ``f(x, i)`` returns the
    values of the functions of brackets ``i`` (an index array) at ``x`` (same shape).  The same
    bisection, element by element, with one call of ``f`` per step for all the brackets still
    open, so each root is the one :func:`bracketed_root` finds."""
    lo = np.array(a, dtype=float, ndmin=1)
    hi = np.array(b, dtype=float, ndmin=1)
    lo, hi = np.broadcast_arrays(lo, hi)
    lo, hi = lo.copy(), hi.copy()
    every = np.arange(lo.size)
    fa, fb = np.asarray(f(lo, every), dtype=float), np.asarray(f(hi, every), dtype=float)
    out = np.full(lo.shape, np.nan)
    out[fa == 0.0] = lo[fa == 0.0]
    at_b = (fb == 0.0) & ~(fa == 0.0)
    out[at_b] = hi[at_b]
    active = ~((fa == 0.0) | (fb == 0.0))
    if np.any(active & ~(np.copysign(1.0, fa) != np.copysign(1.0, fb))):
        k = int(np.flatnonzero(active & ~(np.copysign(1.0, fa) != np.copysign(1.0, fb)))[0])
        raise ValueError(f"f({lo[k]}) and f({hi[k]}) have the same sign")
    for _ in range(maxiter):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        mid = 0.5 * (lo[idx] + hi[idx])
        stop = (mid == lo[idx]) | (mid == hi[idx]) | (hi[idx] - lo[idx] <= 1e-3 * (xtol + rtol * np.abs(mid)))
        out[idx[stop]] = mid[stop]
        active[idx[stop]] = False
        idx, mid = idx[~stop], mid[~stop]
        if not idx.size:
            break
        fm = np.asarray(f(mid, idx), dtype=float)
        zero = fm == 0.0
        out[idx[zero]] = mid[zero]
        active[idx[zero]] = False
        same = ~zero & (np.copysign(1.0, fm) == np.copysign(1.0, fa[idx]))
        lo[idx[same]], fa[idx[same]] = mid[same], fm[same]
        other = ~zero & ~same
        hi[idx[other]] = mid[other]
    rest = active
    out[rest] = 0.5 * (lo[rest] + hi[rest])
    return out
