"""Motion laws s(eta) of section 3.2: seventh-degree polynomial, trapezoid, bang-bang.

A motion law maps normalised time ``eta = t / t_f`` in ``[0, 1]`` to the normalised path
coordinate ``s`` in ``[0, 1]`` (the fraction of the whole one-way path travelled).
:meth:`MotionLaw.evaluate` returns ``s`` and its first three derivatives **with respect to
eta**; the thesis prints the time derivatives, ``ds/dt = s'(eta)/t_f``,
``d2s/dt2 = s''(eta)/t_f^2`` (eqs. 3.21-3.22, 3.24-3.25, 3.27-3.28), and the division by
``t_f`` is done in :mod:`adeptsim.trajectory`.

Every law here is a piecewise polynomial: ``breakpoints`` are the interior eta where a
derivative jumps, and piece ``k`` is the polynomial between breakpoints ``k-1`` and ``k``.
Within a piece everything is exact; at a jump of ``s''`` the jerk contains a Dirac
impulse, which is *not* represented (``s'''`` is the jerk of the smooth parts, 0 inside the
pieces of the trapezoid and bang-bang laws).  Outside ``[0, 1]`` the law is at rest
(``s = 0`` before, ``s = 1`` after, derivatives 0).

:data:`LAWS` maps the YAML name (``profile.law``) to the class; :func:`get_law` builds one.
"""

from __future__ import annotations

from abc import ABC
from typing import ClassVar

import numpy as np
from numpy.polynomial import polynomial as P

from adeptsim.errors import InputError

__all__ = ["MotionLaw", "Poly7", "Trapezoid", "BangBang", "LAWS", "get_law", "register_law"]

#: YAML name (``profile.law``) -> motion-law class.
LAWS: dict[str, type["MotionLaw"]] = {}


def register_law(name: str):
    """Class decorator: register a :class:`MotionLaw` subclass under ``name``."""

    def deco(cls):
        cls.name = name
        LAWS[name] = cls
        return cls

    return deco


class MotionLaw(ABC):
    """Piecewise-polynomial motion law ``s(eta)`` (module doc).

    Subclasses set ``self._pieces`` to a list of ``(anchor, coefficients)``: piece ``k`` is
    ``s = sum_i c_i (eta - anchor)^i`` (anchoring at a piece end keeps ``s(1) = 1`` exact),
    and ``self.breakpoints`` to the interior breakpoints (increasing, one fewer than pieces).
    ``parameters`` names the keyword arguments the constructor accepts.
    """

    name: ClassVar[str] = ""
    parameters: ClassVar[tuple[str, ...]] = ()
    breakpoints: np.ndarray
    _pieces: list[tuple[float, np.ndarray]]

    def __repr__(self) -> str:
        args = ", ".join(f"{p}={getattr(self, p)!r}" for p in self.parameters)
        return f"{type(self).__name__}({args})"

    @property
    def n_pieces(self) -> int:
        return len(self._pieces)

    @property
    def intervals(self) -> np.ndarray:
        """``(n_pieces, 2)`` array of the eta interval of each piece."""
        edges = np.concatenate([[0.0], self.breakpoints, [1.0]])
        return np.column_stack([edges[:-1], edges[1:]])

    def piece_index(self, eta) -> np.ndarray:
        """Piece holding each eta (a breakpoint belongs to the piece before it, as in eq. 3.23)."""
        return np.searchsorted(self.breakpoints, np.asarray(eta, dtype=float), side="left")

    def _piece_eval(self, k: int, eta: np.ndarray) -> tuple[np.ndarray, ...]:
        anchor, c = self._pieces[k]
        x = eta - anchor
        out = []
        for _ in range(4):
            out.append(P.polyval(x, c) if c.size else np.zeros_like(x))
            c = P.polyder(c) if c.size > 1 else np.zeros(0)
        return tuple(out)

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


@register_law("poly7")
class Poly7(MotionLaw):
    """Seventh-degree polynomial, eqs. (3.20)-(3.22):
    ``s = -20 eta^7 + 70 eta^6 - 84 eta^5 + 35 eta^4``.

    The unique degree-7 polynomial with s(0) = 0, s(1) = 1 and zero first, second and third
    derivatives at both ends (Table 3.2).  The printed general form ends in "a_0 eta^2"
    (read a_0); the printed eqs. 3.21-3.22 are ``s'/t_f`` and ``s''/t_f^2``; the jerk
    ``s''' = -4200 eta^4 + 8400 eta^3 - 5040 eta^2 + 840 eta`` is their derivative.
    Peak ``s' = 35/16`` at eta = 1/2.
    """

    def __init__(self):
        self.breakpoints = np.empty(0)
        self._pieces = [(0.0, np.array([0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0]))]


@register_law("trapezoid")
class Trapezoid(MotionLaw):
    """Trapezoidal velocity profile, eqs. (3.23)-(3.25), acceleration fraction ``tau``.

    ``k_v = 1/(1 - tau)``, ``k_a = k_v/tau``::

        s = k_a eta^2 / 2                   for eta <= tau
        s = k_v (eta - tau/2)               for tau < eta <= 1 - tau
        s = 1 - k_a (1 - eta)^2 / 2         for eta > 1 - tau

    Eq. (3.25) as printed gives ``+k_a/t_f^2`` in the deceleration phase; the derivative of
    eq. (3.24) is ``-k_a`` there, which is used.  ``tau = 1/2`` is the bang-bang law.
    ``s''`` jumps at 0, tau, 1 - tau and 1 (breakpoints ``[tau, 1 - tau]``); the jerk is 0
    inside the pieces (Dirac impulses at the jumps ignored).

    Parameters
    ----------
    accel_fraction : tau in (0, 0.5] (``profile.accel_fraction``); 1/4 and 1/8 in Table 3.4.
    """

    parameters = ("accel_fraction",)

    def __init__(self, accel_fraction: float = 0.25):
        try:
            tau = float(accel_fraction)
        except (TypeError, ValueError):
            raise InputError("profile.accel_fraction",
                             f"accel_fraction = {accel_fraction!r} is not a number; allowed: 0 < tau <= 0.5") from None
        if not (0.0 < tau <= 0.5):
            raise InputError("profile.accel_fraction", f"accel_fraction = {tau:g} is outside (0, 0.5]; "
                             "tau is the fraction of t_f spent accelerating (and again decelerating)")
        self.accel_fraction = tau
        kv = 1.0 / (1.0 - tau)
        ka = kv / tau
        self.k_v, self.k_a = kv, ka
        accel = (0.0, np.array([0.0, 0.0, 0.5 * ka]))
        decel = (1.0, np.array([1.0, 0.0, -0.5 * ka]))
        if tau == 0.5:
            self.breakpoints = np.array([0.5])
            self._pieces = [accel, decel]
        else:
            self.breakpoints = np.array([tau, 1.0 - tau])
            self._pieces = [accel, (tau, np.array([0.5 * tau * kv, kv])), decel]


@register_law("bangbang")
class BangBang(MotionLaw):
    """Bang-bang (constant acceleration, then constant deceleration), eqs. (3.26)-(3.28).

    ``s = 2 eta^2`` for eta <= 1/2 and ``s = 1 - 2 (eta - 1)^2`` for eta > 1/2.  The printed
    eq. (3.26) gives ``-2 (eta - 1)^2`` for the second half, missing the "1 -": it would
    make s negative and discontinuous; eqs. (3.27)-(3.28) (``s' = -4 (eta - 1)``,
    ``s'' = -4``) are the derivatives of the corrected form.  Peak ``s' = 2`` at eta = 1/2;
    ``s''`` jumps at 0, 1/2 and 1, the jerk is 0 inside the pieces.
    """

    def __init__(self):
        self.breakpoints = np.array([0.5])
        self._pieces = [(0.0, np.array([0.0, 0.0, 2.0])), (1.0, np.array([1.0, 0.0, -2.0]))]


def get_law(name: str, **params) -> MotionLaw:
    """Build the motion law registered as ``name`` (:data:`LAWS`) with its parameters.

    Raises :class:`~adeptsim.errors.InputError` on ``profile.law`` for an unknown name and on
    ``profile.<param>`` for a parameter the law does not take (or a bad value).
    """
    if name not in LAWS:
        raise InputError("profile.law", f"unknown motion law {name!r}; allowed: {', '.join(sorted(LAWS))}")
    cls = LAWS[name]
    for key in params:
        if key not in cls.parameters:
            takes = ", ".join(cls.parameters) if cls.parameters else "no parameters"
            raise InputError(f"profile.{key}", f"law {name!r} does not take {key!r} (it takes {takes})")
    return cls(**params)
