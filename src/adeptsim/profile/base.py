"""Motion laws s(eta): the common interface and the piecewise-polynomial base of section 3.2.

A motion law maps normalised time ``eta = t / t_f`` in ``[0, 1]`` to the normalised path
coordinate ``s`` in ``[0, 1]`` (the fraction of the whole one-way path travelled).
:meth:`Law.evaluate` returns ``s`` and its first three derivatives **with respect to
eta**; the thesis prints the time derivatives, ``ds/dt = s'(eta)/t_f``,
``d2s/dt2 = s''(eta)/t_f^2`` (eqs. 3.21-3.22, 3.24-3.25, 3.27-3.28), and the division by
``t_f`` is done in :mod:`adeptsim.trajectory`.

``breakpoints`` are the interior eta where a derivative jumps; piece ``k`` lies between
breakpoints ``k-1`` and ``k``, and ``evaluate(eta, piece=k)`` continues piece ``k`` beyond
its ends (one-sided limits at the breakpoints).  At a jump of ``s''`` the jerk contains a
Dirac impulse, which is *not* represented (the third derivative is that of the smooth
parts).  Outside ``[0, 1]`` the law is at rest (``s = 0`` before, ``s = 1`` after,
derivatives 0).

A law whose duration is its own output (``jerk_limited``, ``time_optimal``) sets
``duration`` [s]; the trajectory then uses it as ``t_f``.  ``jump_nodes = True`` asks
:func:`adeptsim.trajectory.sample_trajectory` to put every breakpoint on a sample node (the
shaped and time-optimal laws; the analytic laws keep the uniform grid of the thesis runs).

:data:`~adeptsim.profile.registry.LAWS` maps the YAML name (``profile.law``) to the class;
:func:`get_law` builds one.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
from numpy.polynomial import polynomial as P

from adeptsim.errors import InputError

from .registry import LAWS, register_law

__all__ = ["Law", "MotionLaw", "LAWS", "get_law", "register_law", "numeric_peak_rate"]


class Law(ABC):
    """Interface of every motion law ``s(eta)`` (module doc)."""

    name: ClassVar[str] = ""
    #: Case keys (``profile.<key>``) the law takes.
    parameters: ClassVar[tuple[str, ...]] = ()
    #: Duration [s] fixed by the law itself (None: the case's ``profile.cycle_time``).
    duration: float | None = None
    #: Put the breakpoints on sample nodes (module doc).
    jump_nodes: ClassVar[bool] = False
    #: The law is designed under ``robot.motors`` (the case is refused without them).
    needs_motors: ClassVar[bool] = False
    breakpoints: np.ndarray

    @classmethod
    def build(cls, params: dict, context) -> "Law":
        """The law from its case parameters and a :class:`~adeptsim.profile.context.LawContext`
        (path, robot, cycle time, ...); the analytic laws need only their parameters."""
        return cls(**params)

    def __repr__(self) -> str:
        args = ", ".join(f"{p}={getattr(self, p, None)!r}" for p in self.parameters)
        return f"{type(self).__name__}({args})"

    @property
    def n_pieces(self) -> int:
        return len(self.breakpoints) + 1

    @property
    def intervals(self) -> np.ndarray:
        """``(n_pieces, 2)`` array of the eta interval of each piece."""
        edges = np.concatenate([[0.0], self.breakpoints, [1.0]])
        return np.column_stack([edges[:-1], edges[1:]])

    def piece_index(self, eta) -> np.ndarray:
        """Piece holding each eta (a breakpoint belongs to the piece before it, as in eq. 3.23)."""
        return np.searchsorted(self.breakpoints, np.asarray(eta, dtype=float), side="left")

    @abstractmethod
    def evaluate(self, eta, piece: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(s, s', s'', s''')`` at normalised times ``eta``, derivatives w.r.t. eta."""

    def peak_rate(self) -> tuple[float, float]:
        """``(eta*, s'(eta*))``: the largest ``s'`` and the earliest eta where it is reached."""
        return numeric_peak_rate(self)


def positive_param(field: str, value) -> float:
    """The law parameter ``field`` as a finite positive float, or :class:`InputError` on ``field``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"{field} = {value!r} is not a number") from None
    if not (np.isfinite(x) and x > 0):
        raise InputError(field, f"{field} = {value!r}; a finite positive value is required")
    return x


def numeric_peak_rate(law: Law, n: int = 257) -> tuple[float, float]:
    """Peak of ``s'`` for a law without polynomial pieces: each piece on ``n`` points, the best
    point refined by bounded Brent minimisation (``xatol = 1e-13``)."""
    from scipy.optimize import minimize_scalar

    best_v, best_x = -np.inf, 0.0
    for k, (a, b) in enumerate(law.intervals):
        if b - a <= 1e-15:
            continue
        grid = np.linspace(a, b, n)
        v = law.evaluate(grid, piece=k)[1]
        i = int(np.argmax(v))
        cand = [(float(v[i]), float(grid[i]))]
        if 0 < i < n - 1:
            res = minimize_scalar(lambda x: -float(law.evaluate([x], piece=k)[1][0]),
                                  bounds=(grid[i - 1], grid[i + 1]), method="bounded", options={"xatol": 1e-13})
            cand.append((-float(res.fun), float(res.x)))
        for val, x in cand:
            if val > best_v:
                best_v, best_x = val, x
    return best_x, best_v


class MotionLaw(Law):
    """Piecewise-polynomial motion law ``s(eta)`` (module doc).

    Subclasses set ``self._pieces`` to a list of ``(anchor, coefficients)``: piece ``k`` is
    ``s = sum_i c_i (eta - anchor)^i`` (anchoring at a piece end keeps ``s(1) = 1`` exact),
    and ``self.breakpoints`` to the interior breakpoints (increasing, one fewer than pieces).
    ``parameters`` names the keyword arguments the constructor accepts.
    """

    _pieces: list[tuple[float, np.ndarray]]

    @property
    def n_pieces(self) -> int:
        return len(self._pieces)

    def _piece_coefficients(self, k: int) -> tuple[float, tuple[np.ndarray, ...]]:
        """The anchor and the coefficients of ``s`` and its first three derivatives on piece
        ``k``, differentiated once per piece (a law evaluated point by point, as a root search
        does, would otherwise differentiate at every call)."""
        anchor, c = self._pieces[k]
        cache = self.__dict__.setdefault("_derivative_cache", {})
        hit = cache.get(k)
        if hit is not None and hit[0] is c:
            return anchor, hit[1]
        coeffs = []
        d = c
        for _ in range(4):
            coeffs.append(d)
            d = P.polyder(d) if d.size > 1 else np.zeros(0)
        cache[k] = (c, tuple(coeffs))
        return anchor, cache[k][1]

    def _piece_eval(self, k: int, eta: np.ndarray) -> tuple[np.ndarray, ...]:
        anchor, coeffs = self._piece_coefficients(k)
        x = eta - anchor
        return tuple(P.polyval(x, c) if c.size else np.zeros_like(x) for c in coeffs)

    def evaluate(self, eta, piece: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(s, s', s'', s''')`` at normalised times ``eta`` (array), derivatives w.r.t. eta
        (the law's eqs. 3.20-3.22, 3.23-3.25 or 3.26-3.28 without the ``1/t_f`` factors).

        ``piece`` (optional) evaluates every eta with the polynomial of that piece (no rest
        clamping), which gives one-sided limits at breakpoints.
        """
        eta = np.atleast_1d(np.asarray(eta, dtype=float))
        if piece is not None:
            return self._piece_eval(piece, eta)
        s, s1, s2, s3 = (np.zeros_like(eta) for _ in range(4))
        s[eta > 1.0] = 1.0
        inside = (eta >= 0.0) & (eta <= 1.0)
        k = self.piece_index(eta)
        for i in np.unique(k[inside]):
            m = inside & (k == i)
            s[m], s1[m], s2[m], s3[m] = self._piece_eval(int(i), eta[m])
        return s, s1, s2, s3

    def peak_rate(self) -> tuple[float, float]:
        """``(eta*, s'(eta*))``: the largest ``s'`` and the earliest eta where it is reached.

        Exact for piecewise polynomials: the candidates are the piece ends and the real roots
        of ``s''`` inside each piece.
        """
        etas, rates = [], []
        for k, (a, b) in enumerate(self.intervals):
            anchor, c = self._pieces[k]
            cand = [a, b]
            c2 = P.polytrim(P.polyder(c, 2)) if c.size > 2 else np.zeros(1)
            if c2.size > 1:  # non-constant s'': its real roots inside the piece
                c3 = P.polyder(c2)
                for r in P.polyroots(c2):
                    if abs(r.imag) < 1e-9:
                        x = r.real
                        d3 = P.polyval(x, c3)
                        if d3 != 0.0:  # one Newton step polishes the companion-matrix root
                            x -= P.polyval(x, c2) / d3
                        if a <= x + anchor <= b:
                            cand.append(x + anchor)
            cand = np.array(cand)
            etas.append(cand)
            rates.append(self._piece_eval(k, cand)[1])
        etas, rates = np.concatenate(etas), np.concatenate(rates)
        best = float(np.max(rates))
        at = etas[rates >= best * (1.0 - 1e-12)]
        return float(np.min(at)), best



def get_law(name: str, **params) -> Law:
    """Build the motion law registered as ``name`` (:data:`LAWS`) with its parameters.

    Raises :class:`~adeptsim.errors.InputError` on ``law`` for an unknown name and on the
    parameter's name for a parameter the law does not take (or a bad value).
    """
    if name not in LAWS:
        raise InputError("law", f"unknown motion law {name!r}; allowed: {', '.join(sorted(LAWS))}")
    cls = LAWS[name]
    for key in params:
        if key not in cls.parameters:
            takes = ", ".join(cls.parameters) if cls.parameters else "no parameters"
            raise InputError(key, f"law {name!r} does not take {key!r} (it takes {takes})")
    return cls(**params)
