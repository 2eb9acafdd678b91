"""Validators of the numerical core: one per kind of check.

The core raises :class:`~adeptsim.errors.InputError` with its *own* parameter name (``dt``,
``damping_ratio``, ``payload``, ``torques``); the stage layer maps that name to the case key
or the CLI option the user wrote (:mod:`adeptsim.stages`).
"""

from __future__ import annotations

import math

import numpy as np

from adeptsim.errors import InputError

__all__ = ["number", "fraction", "finite_vector", "rows"]


def number(value, name: str, unit: str = "", *, minimum: float = 0.0, strict: bool = True) -> float:
    """``value`` as a finite float ``> minimum`` (``>= minimum`` unless ``strict``)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(name, f"{value!r} is not a number") from None
    ok = math.isfinite(x) and (x > minimum if strict else x >= minimum)
    if not ok:
        rel = ">" if strict else ">="
        raise InputError(name, f"{name} = {value!r}{' ' + unit if unit else ''}; allowed: a finite value {rel} {minimum:g}")
    return x


def fraction(value, name: str, *, low: float = 0.0, high: float = 1.0) -> float:
    """``value`` as a float in ``[low, high)``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(name, f"{value!r} is not a number") from None
    if not low <= x < high:
        raise InputError(name, f"{name} = {value!r}; allowed: {low:g} <= {name} < {high:g}")
    return x


def finite_vector(value, name: str, size: int, unit: str = "") -> np.ndarray:
    """``value`` as a finite float vector of ``size`` components."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, f"{value!r} is not a vector of numbers") from None
    if v.shape != (size,) or not np.all(np.isfinite(v)):
        raise InputError(name, f"expected {size} finite components{' [' + unit + ']' if unit else ''}, got {value!r}")
    return v


def rows(value, name: str, width: int, n: int | None = None) -> np.ndarray:
    """``value`` as a float array ``(n, width)`` (a single row ``(width,)`` becomes ``(1, width)``)."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width or (n is not None and a.shape[0] != n):
        raise InputError(name, f"expected shape ({'n' if n is None else n}, {width}), got {np.shape(value)}")
    return a
