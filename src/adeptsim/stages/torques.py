"""Torque files for ``simulate --direct --torques FILE``: reading, checking, and putting them on
the case's time grid."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .. import canonical
from ..errors import InputError

FLAG = "--torques"
#: Relative tolerance [-] on times that count as "the same grid".
TIME_TOL = 1e-9


def file_digest(path: Path) -> str:
    """SHA-256 (16 hex) of a file's bytes: the identity of a torque file is its content."""
    p = Path(path)
    try:
        return canonical.file_digest(p, 16)
    except OSError as exc:
        raise InputError(f"{FLAG} {p}", f"cannot read torques ({exc.__class__.__name__})") from None


def _read_text(p: Path) -> np.ndarray:
    """Numbers of a CSV/whitespace table; a first line of column names (``t,tau_l,tau_r``) and
    ``#`` comments are skipped."""
    delim = "," if p.suffix.lower() == ".csv" else None
    lines = [ln.split("#", 1)[0].strip() for ln in p.read_text().splitlines()]
    lines = [ln for ln in lines if ln]
    if not lines:
        raise ValueError("no rows")
    first = lines[0].split(delim)
    try:
        [float(v) for v in first]
    except ValueError:
        lines = lines[1:]  # a header line of column names
        if not lines:
            raise ValueError("a header line and no rows of numbers")
    try:
        rows = [[float(v) for v in ln.split(delim)] for ln in lines]
    except ValueError as exc:
        raise ValueError(f"a row that is not numbers ({exc})") from None
    if len({len(r) for r in rows}) > 1:
        raise ValueError("rows of different lengths")
    return np.array(rows, dtype=float).reshape(len(rows), -1)


def read_torques(path: Path) -> tuple[np.ndarray | None, np.ndarray]:
    """``(t, tau)`` of a torque file: CSV/TXT with columns (t, tau_left, tau_right) or
    (tau_left, tau_right), optionally a header line; ``.npy`` (n, 2) or (n, 3); or a
    ``simulate`` artefact (its IDM torques).  ``t`` [s] is None without a time column."""
    from ..artifacts import read_artifact
    from ..errors import ArtifactError

    p = Path(path)
    where = f"{FLAG} {p}"
    if not p.is_file():
        raise InputError(where, "file not found")
    try:
        if p.suffix == ".h5":
            art = read_artifact(p, "simulate")
            arr = np.column_stack([art["sim/t"], art["sim/tau"]])
        elif p.suffix == ".npy":
            arr = np.load(p, allow_pickle=False)
        else:
            arr = _read_text(p)
    except ArtifactError as exc:
        raise InputError(where, f"not a simulate artefact ({exc})") from None
    except (ValueError, OSError, UnicodeDecodeError) as exc:
        raise InputError(where, f"cannot read torques ({exc})") from None
    arr = np.asarray(arr, dtype=float)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or arr.shape[0] < 2:
        raise InputError(where, f"expected columns t,tau_l,tau_r or tau_l,tau_r [s, N m] on at least 2 rows, "
                                f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(where, "non-finite values")
    return (arr[:, 0], arr[:, 1:]) if arr.shape[1] == 3 else (None, arr)


def on_case_grid(path: Path, t_case: np.ndarray, log: Callable[[str], None] | None = None) -> np.ndarray:
    """The torques of ``path`` at the case's time nodes ``t_case`` ``(n,)`` [s]: as given when the
    file has the same nodes (or no time column and ``n`` rows); interpolated linearly when its
    time column covers ``[t_case[0], t_case[-1]]`` on another grid (a log line says so);
    otherwise refused with the grid that is expected."""
    t_file, tau = read_torques(path)
    n = t_case.size
    where = f"{FLAG} {path}"
    span = float(t_case[-1] - t_case[0])
    h = float(np.median(np.diff(np.unique(t_case))))
    expected = (f"this case simulates t = {t_case[0]:g} .. {t_case[-1]:g} s on {n} time nodes (step {h:.4g} s; "
                f"write them with `adeptsim simulate` and read sim/t)")
    tol = TIME_TOL * max(span, 1.0)
    if t_file is None:
        if tau.shape[0] != n:
            raise InputError(where, f"{tau.shape[0]} rows without a time column; {expected}")
        return tau
    if t_file.size == n and np.max(np.abs(t_file - t_case)) <= tol:
        return tau
    if np.any(np.diff(t_file) < 0):
        raise InputError(where, "its time column decreases; times must be non-decreasing")
    if t_file[0] > t_case[0] + tol or t_file[-1] < t_case[-1] - tol:
        raise InputError(where, f"its time column covers {t_file[0]:g} .. {t_file[-1]:g} s; {expected}")
    out = np.column_stack([np.interp(t_case, t_file, tau[:, j]) for j in range(tau.shape[1])])
    if log:
        log(f"{where}: {t_file.size} samples interpolated linearly onto the case's {n} time nodes")
    return out
