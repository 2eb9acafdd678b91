"""A scalar root finder for the core (no scipy.optimize on the simulation path).

``scipy.optimize`` takes about two seconds to import with scipy 1.17, longer than a whole
simulation; the core needs only bracketed roots of smooth scalar functions (the clamped-free
mode eigenvalues, the time at which the path parameter reaches a path breakpoint), for which
bisection to the same tolerance as :func:`scipy.optimize.brentq` is exact enough and cheap
(about 50 evaluations).  ``tests/test_model_shapes.py`` checks it against brentq.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

__all__ = ["bracketed_root"]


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
