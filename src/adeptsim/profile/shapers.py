"""Input shapers: impulse sequences that cancel the residual vibration of a mode.

A shaper is a sequence of impulses ``A_i`` (``sum_i A_i = 1``) at times ``t_i``, stored as the
phases ``theta_i = omega_d t_i`` of the design mode (natural angular frequency ``omega``,
damping ratio ``zeta_s``, ``omega_d = omega sqrt(1 - zeta_s^2)``); the shaped command is the
convolution of the command with the sequence.  The residual vibration of a mode of natural
angular frequency ``r omega`` and damping ratio ``zeta`` after the last impulse, relative to a
single unit impulse, is (Singer and Seering 1990, eqs. 2-4)

    V(r, zeta) = exp(-zeta r tau_N) sqrt(C^2 + S^2),
    C = sum_i A_i exp(zeta r tau_i) cos(r sqrt(1 - zeta^2) tau_i),
    S = sum_i A_i exp(zeta r tau_i) sin(r sqrt(1 - zeta^2) tau_i),

with ``tau_i = omega t_i = theta_i / sqrt(1 - zeta_s^2)`` (the impulse times in radians of the
design natural frequency, ``tau_N`` the last); :func:`sensitivity` computes exactly this.
Undamped (``zeta = zeta_s = 0``) it is ``V(r) = |sum_i A_i exp(j r theta_i)|``.  With
``K = exp(-zeta_s pi / sqrt(1 - zeta_s^2))``:

``zv``
    ``A = [1, K] / (1 + K)`` at ``theta = [0, pi]`` (half a damped period); undamped
    ``V(r) = |cos(pi r / 2)|``.
``zvd``
    ``A = [1, 2K, K^2] / (1 + K)^2`` at ``[0, pi, 2 pi]``: ``V`` and ``dV/dr`` vanish at r = 1.
``mzv``
    The modified ZV of Singhose: three impulses 3/8 of a damped period apart (``theta = [0,
    3 pi/4, 3 pi/2]``, i.e. spaced three quarters of the ZVD spacing ``pi``; Klipper's
    ``klippy/extras/shaper_defs.py``, ``get_mzv_shaper``: ``t = [0, 0.375, 0.75] t_d``),
    ``A = [1 - 1/sqrt 2, (sqrt 2 - 1) K', (1 - 1/sqrt 2) K'^2]`` normalised, with
    ``K' = exp(-3 zeta_s pi / (4 sqrt(1 - zeta_s^2)))``: ``V = 0`` at r = 1 (and r = 5/3),
    shorter than ZVD, more robust than ZV.
``ei``
    Extra-insensitive (Singhose, Seering and Singer 1994; Singhose, Porter, Tuttle and Singer
    1997) for a tolerable vibration ``V_tol = 5 %``, three impulses defined by: the residual is
    ``V_tol`` at the design frequency with ``dV/dr = 0`` there (a hump at r = 1) and exactly 0
    at two frequencies ``r_l < 1 < r_h`` on either side, so ``V <= V_tol`` over the band
    between them.  Undamped, in closed form: ``A = [(1 + V), 2 (1 - V), (1 + V)] / 4`` at
    ``[0, pi, 2 pi]`` (``r_l = 0.860``).
``2hump_ei``
    Two-hump EI (Singhose et al. 1997), four impulses defined by: ``V = 0`` at r = 1, two humps
    of height ``V_tol`` (``V = V_tol`` and ``dV/dr = 0``) at ``r_a < 1 < r_b``, and ``V = 0`` at
    two outer frequencies.  Undamped, in closed form: at ``[0, pi, 2 pi, 3 pi]`` with
    ``X = (V^2 (sqrt(1 - V^2) + 1))^(1/3)``, ``A_1 = A_4 = (3 X^2 + 2 X + 3 V^2) / (16 X)``,
    ``A_2 = A_3 = 1/2 - A_1``.

Damped ``ei`` and ``2hump_ei`` (``zeta_s > 0``) solve their defining equations above with the
damped ``V`` (6 and 10 equations: the real and imaginary parts of each zero, value and slope
of each hump; unknowns the amplitudes, times and the frequencies of the zeros and humps) by
Powell's hybrid method (MINPACK ``hybrd``, ``scipy.optimize.root``), continued in ``zeta_s``
from the undamped closed form.
These are the shapers that Singhose's polynomial fits in ``zeta`` approximate (Klipper's
``get_ei_shaper`` and ``get_2hump_ei_shaper``: the same amplitudes to ~1e-3, the same times to
~3e-3 of a period; Klipper's EI puts the last impulse at exactly ``t_d`` and its hump at
r = 0.996 for ``zeta = 0.1``, i.e. the same shaper stretched so that the hump is not on the
design frequency).  A design damping above Klipper's ``max_damping_ratio`` of these shapers
(0.4 and 0.3) is refused: beyond it the zeros run away from r = 1 (the outer zero of the
2-hump EI is at r = 1.8 for ``zeta = 0.32``, and the continuation loses it at 0.38).
:mod:`adeptsim.profile.shaped` applies a sequence to a motion law, with a phase that follows
the local frequency of the mode along the trajectory.
"""

from __future__ import annotations

import functools
import math
from typing import ClassVar

import numpy as np

from adeptsim.errors import InputError

from .registry import SHAPERS, register_shaper

__all__ = ["Shaper", "ZV", "ZVD", "MZV", "EI", "TwoHumpEI", "get_shaper", "sensitivity", "damped_design", "V_TOL",
           "SHAPERS"]

#: Tolerable residual vibration of the EI shapers (5 %).
V_TOL = 0.05


class Shaper:
    """An impulse sequence: ``amplitudes`` (sum 1) at ``phases`` [rad] of the damped mode."""

    name: ClassVar[str] = ""
    #: Largest design damping ratio of the shaper (inclusive), None for any ``zeta < 1``: the
    #: table the case schema checks ``profile.shaper.damping_ratio`` against.
    max_damping_ratio: ClassVar[float | None] = None
    amplitudes: np.ndarray
    phases: np.ndarray

    def __init__(self, damping_ratio: float = 0.0):
        z = float(damping_ratio)
        top = self.max_damping_ratio
        if not (0.0 <= z < 1.0 and (top is None or z <= top)):
            allowed = "0 <= zeta < 1" if top is None else f"0 <= zeta <= {top} (Klipper's table); use zv, zvd or mzv"
            raise InputError("damping_ratio", f"damping_ratio = {damping_ratio!r}: the {self.name} shaper is designed "
                             f"for {allowed}")
        self.damping_ratio = z
        a, th = self._sequence(z)
        a = np.asarray(a, dtype=float)
        self.amplitudes = a / a.sum()
        self.phases = np.asarray(th, dtype=float)

    def _sequence(self, zeta: float):  # pragma: no cover - abstract
        raise NotImplementedError

    @staticmethod
    def _K(zeta: float, factor: float = 1.0) -> float:
        return math.exp(-factor * zeta * math.pi / math.sqrt(1.0 - zeta * zeta))

    @property
    def phase_span(self) -> float:
        """Phase of the last impulse [rad] (its duration is ``phase_span / omega_d``)."""
        return float(self.phases[-1])

    def duration(self, frequency_hz: float) -> float:
        """Duration [s] at a constant natural frequency ``frequency_hz`` [Hz]."""
        wd = 2 * math.pi * frequency_hz * math.sqrt(1.0 - self.damping_ratio**2)
        return self.phase_span / wd

    def __repr__(self) -> str:
        return f"{type(self).__name__}(damping_ratio={self.damping_ratio!r})"


@register_shaper("zv")
class ZV(Shaper):
    """Zero vibration (Singer and Seering 1990): two impulses half a damped period apart."""

    def _sequence(self, z):
        K = self._K(z)
        return [1.0, K], [0.0, math.pi]


@register_shaper("zvd")
class ZVD(Shaper):
    """Zero vibration and derivative (Singer and Seering 1990): three impulses."""

    def _sequence(self, z):
        K = self._K(z)
        return [1.0, 2 * K, K * K], [0.0, math.pi, 2 * math.pi]


@register_shaper("mzv")
class MZV(Shaper):
    """Modified ZV (Singhose): three impulses 3/8 of a damped period apart."""

    def _sequence(self, z):
        K = self._K(z, 0.75)
        a1 = 1.0 - 1.0 / math.sqrt(2.0)
        return [a1, (math.sqrt(2.0) - 1.0) * K, a1 * K * K], [0.0, 0.75 * math.pi, 1.5 * math.pi]


def _parts(A, tau, r: float, zeta: float):
    """``C, S`` of the module doc at the ratio ``r`` and their derivatives with respect to r."""
    b = math.sqrt(1.0 - zeta * zeta)
    e = A * np.exp(zeta * r * tau)
    co, si = np.cos(b * r * tau), np.sin(b * r * tau)
    return (float(e @ co), float(e @ si), float((e * tau) @ (zeta * co - b * si)),
            float((e * tau) @ (zeta * si + b * co)))


def _value(A, tau, r, zeta) -> float:
    c, s, _, _ = _parts(A, tau, r, zeta)
    return math.exp(-zeta * r * tau[-1]) * math.hypot(c, s)


def _slope(A, tau, r, zeta) -> float:
    """``d ln V / dr`` (0 at a hump)."""
    c, s, dc, ds = _parts(A, tau, r, zeta)
    return (c * dc + s * ds) / (c * c + s * s) - zeta * tau[-1]


def _zero(A, tau, r, zeta):
    c, s, _, _ = _parts(A, tau, r, zeta)
    return [c, s]


def _ei_equations(x, zeta):
    """EI: ``x = [A_1, A_2, tau_2, tau_3, r_l, r_h]``; V(1) = V_tol, dV/dr(1) = 0, V(r_l) = V(r_h) = 0."""
    A, tau = np.array([x[0], x[1], 1.0 - x[0] - x[1]]), np.array([0.0, x[2], x[3]])
    return [_value(A, tau, 1.0, zeta) / V_TOL - 1.0, _slope(A, tau, 1.0, zeta),
            *_zero(A, tau, x[4], zeta), *_zero(A, tau, x[5], zeta)]


def _ei_unpack(x):
    return [x[0], x[1], 1.0 - x[0] - x[1]], [0.0, x[2], x[3]], [x[4], 1.0, x[5]]


def _ei_undamped():
    v = V_TOL
    r_l = math.acos(-(1 - v) / (1 + v)) / math.pi  # V(r) = |(1 + v)/2 cos(pi r) + (1 - v)/2|
    return np.array([(1 + v) / 4, (1 - v) / 2, math.pi, 2 * math.pi, r_l, 2.0 - r_l])


def _hump2_equations(x, zeta):
    """2-hump EI: ``x = [A_1..A_3, tau_2..tau_4, r_a, r_b, r_l, r_h]``; V(1) = 0, V = V_tol and
    dV/dr = 0 at r_a and r_b, V(r_l) = V(r_h) = 0."""
    A = np.array([x[0], x[1], x[2], 1.0 - x[0] - x[1] - x[2]])
    tau = np.array([0.0, x[3], x[4], x[5]])
    out = _zero(A, tau, 1.0, zeta)
    for r in x[6:8]:
        out += [_value(A, tau, r, zeta) / V_TOL - 1.0, _slope(A, tau, r, zeta)]
    return out + _zero(A, tau, x[8], zeta) + _zero(A, tau, x[9], zeta)


def _hump2_unpack(x):
    return [x[0], x[1], x[2], 1.0 - x[0] - x[1] - x[2]], [0.0, x[3], x[4], x[5]], [x[8], x[6], 1.0, x[7], x[9]]


def _hump2_a1() -> float:
    v2 = V_TOL**2
    X = (v2 * (math.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
    return (3 * X * X + 2 * X + 3 * v2) / (16 * X)


def _hump2_undamped():
    # V(r) = |2 A_1 cos(3 x) + (1 - 2 A_1) cos(x)|, x = pi r / 2: humps at
    # sin^2 x = (1 + 16 A_1) / (24 A_1), outer zeros at cos^2 x = 1 - 1 / (8 A_1)
    a1 = _hump2_a1()
    r_a = 2.0 / math.pi * math.asin(math.sqrt((1 + 16 * a1) / (24 * a1)))
    r_l = 2.0 / math.pi * math.acos(math.sqrt(1.0 - 1.0 / (8 * a1)))
    return np.array([a1, 0.5 - a1, 0.5 - a1, math.pi, 2 * math.pi, 3 * math.pi, r_a, 2.0 - r_a, r_l, 2.0 - r_l])


_DESIGNS = {"ei": (_ei_equations, _ei_unpack, _ei_undamped),
            "2hump_ei": (_hump2_equations, _hump2_unpack, _hump2_undamped)}


@functools.lru_cache(maxsize=64)
def damped_design(kind: str, zeta: float):
    """The damped ``ei`` or ``2hump_ei`` for the design damping ``zeta`` (module doc): the
    amplitudes, the impulse times ``tau_i = omega t_i`` [rad of the natural frequency] and
    the frequency ratios of its zeros and humps (in increasing order, 1 included), each a
    tuple.  Powell's hybrid method (``scipy.optimize.root``, ``hybr``) continued in steps of
    0.02 from the undamped closed form; :class:`InputError` when no valid design is found."""
    from scipy.optimize import root

    equations, unpack, undamped = _DESIGNS[kind]
    z = float(zeta)
    top = SHAPERS[kind].max_damping_ratio
    if not (0.0 <= z <= top):
        raise InputError("damping_ratio", f"damping_ratio = {zeta!r}: the damped {kind} shaper is designed "
                         f"for 0 <= zeta <= {top} (Klipper's table); use zv, zvd or mzv")
    x = undamped()
    for zk in np.linspace(0.0, z, max(1, math.ceil(z / 0.02)) + 1)[1:]:
        x = root(equations, x, args=(float(zk),), method="hybr", tol=1e-14).x
    A, tau, ratios = (tuple(float(v) for v in part) for part in unpack(x))
    ok = (max(abs(f) for f in equations(x, z)) < 1e-10 and min(A) > 0 and all(np.diff(tau) > 0)
          and all(np.diff(ratios) > 0))
    if not ok:  # pragma: no cover - within max_damping_ratio the continuation converges
        raise InputError("damping_ratio", f"no damped {kind} shaper found for damping_ratio = {zeta!r}")
    return A, tau, ratios


class _DampedEI(Shaper):
    """An EI family shaper: the closed form undamped, :func:`damped_design` damped."""

    def _undamped(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _sequence(self, z):
        if z == 0.0:
            return self._undamped()
        A, tau, _ = damped_design(self.name, z)
        return list(A), [t * math.sqrt(1.0 - z * z) for t in tau]  # theta_i = omega_d t_i


@register_shaper("ei")
class EI(_DampedEI):
    """Extra-insensitive shaper (Singhose, Seering and Singer 1994), ``V_tol = 5 %``: V = V_tol
    with dV/dr = 0 at the design frequency, V = 0 on either side (module doc)."""

    max_damping_ratio = 0.4  # Klipper's max_damping_ratio of its EI

    def _undamped(self):
        v = V_TOL
        return [0.25 * (1 + v), 0.5 * (1 - v), 0.25 * (1 + v)], [0.0, math.pi, 2 * math.pi]


@register_shaper("2hump_ei")
class TwoHumpEI(_DampedEI):
    """Two-hump extra-insensitive shaper (Singhose et al. 1997), ``V_tol = 5 %``: four impulses,
    V = 0 at the design frequency between two humps of height V_tol (module doc)."""

    max_damping_ratio = 0.3  # Klipper's max_damping_ratio of its 2-hump EI

    def _undamped(self):
        a1 = _hump2_a1()
        return [a1, 0.5 - a1, 0.5 - a1, a1], [0.0, math.pi, 2 * math.pi, 3 * math.pi]


def get_shaper(name: str, damping_ratio: float = 0.0) -> Shaper:
    """The shaper registered as ``name``; :class:`InputError` on ``shaper`` (an unknown name) or
    ``damping_ratio`` (a design damping outside the shaper's range)."""
    if name not in SHAPERS:
        raise InputError("shaper", f"unknown shaper {name!r}; allowed: {', '.join(SHAPERS)}")
    return SHAPERS[name](damping_ratio)


def sensitivity(shaper: Shaper, ratio, zeta: float = 0.0) -> np.ndarray:
    """Residual vibration ``V(r, zeta)`` of the module doc (Singer and Seering 1990, eqs. 2-4):
    ``shaper`` (designed for ``shaper.damping_ratio``) applied to a mode of natural frequency
    ``ratio * f_design`` and damping ratio ``zeta``, relative to a single unit impulse."""
    r = np.atleast_1d(np.asarray(ratio, dtype=float))[:, None]
    th = shaper.phases[None, :] / math.sqrt(1.0 - shaper.damping_ratio**2)  # omega_n t_i
    wn_t = r * th
    decay = np.exp(zeta * wn_t - zeta * wn_t[:, -1:])
    wd_t = wn_t * math.sqrt(1.0 - zeta * zeta)
    c = np.sum(shaper.amplitudes * decay * np.cos(wd_t), axis=1)
    s = np.sum(shaper.amplitudes * decay * np.sin(wd_t), axis=1)
    return np.hypot(c, s)
