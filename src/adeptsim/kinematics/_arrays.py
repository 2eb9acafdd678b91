"""Array conventions of the kinematics (``adeptsim.kinematics``): end-effector points
``(n, 2)`` or ``(2,)``, joint coordinates ``(n, 4)`` or ``(4,)``; a single point or
configuration gives results without their leading axis."""

from __future__ import annotations

from typing import Any

import numpy as np

from adeptsim.errors import InputError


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
